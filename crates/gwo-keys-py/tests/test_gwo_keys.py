"""The Python package against the command and against naive numpy.

Run by .ci/run in a fresh virtual environment with the package installed
from this checkout (``pip install ./crates/gwo-keys-py pytest``). The
shared clips (``../shared`` beside the repository root) are used when
present; without them those tests skip, saying so.
"""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import gwo_keys

ROOT = Path(__file__).resolve().parents[3]
FIXTURES = ROOT / "fixtures"
SHARED = ROOT.parent / "shared"
BIN = Path(os.environ.get("GWO_KEYS_BIN", ROOT / "target" / "release" / "gwo-keys"))
VALID = [
    "piecewise_linear.bvh", "wave.bvh", "six_channels.bvh", "static.bvh", "single_frame.bvh",
    "two_frames.bvh", "crlf_tabs.bvh", "extra_row.bvh", "root_only.bvh", "repeated_axes.bvh",
]


def run_cli(*args):
    if not BIN.exists():
        pytest.fail(f"{BIN} is not built (cargo build --release)")
    return subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True)


def cli(*args):
    done = run_cli(*args)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def shared_clips():
    mocap = SHARED / "mocap"
    if not mocap.is_dir():
        return []
    return sorted(mocap.glob("*.bvh"))


# Flags of the command, and the same request in Python.
REQUESTS = [
    ([], {}),
    (["--count", "7"], {"count": 7}),
    (["--tolerance", "2cm", "--method", "optimal"], {"tolerance": "2cm", "method": "optimal"}),
    (["--per-channel", "--ratio", "0.1", "--interp", "slerp"], {"per_channel": True, "ratio": 0.1, "interp": "slerp"}),
    (["--metric", "channels", "--raw-angles", "--seed", "3"], {"metric": "channels", "raw_angles": True, "seed": 3}),
]


@pytest.mark.parametrize("name", VALID)
def test_the_report_is_the_commands_on_every_fixture(name):
    path = FIXTURES / name
    clip = gwo_keys.load(path)
    for flags, kwargs in REQUESTS:
        done = run_cli("extract", path, "--stable", *flags)
        if done.returncode == 2:
            # Refused: the same one-line message, as BadInput.
            with pytest.raises(gwo_keys.BadInput) as err:
                gwo_keys.extract(clip, **kwargs)
            assert "error: " + str(err.value) == done.stderr.strip(), (name, flags)
            continue
        assert done.returncode == 0, done.stderr
        want = done.stdout.strip()
        got = gwo_keys.extract(clip, **kwargs)
        assert got.to_json() == want, (name, flags)
        assert got.to_dict() == json.loads(want)
        assert list(got.keyframes) == json.loads(want)["keyframes"]


def test_the_report_is_the_commands_on_every_shared_clip():
    clips = shared_clips()
    if not clips:
        pytest.skip(f"{SHARED / 'mocap'} is absent: the shared clips are not checked")
    for path in clips:
        want = cli("extract", path, "--stable")
        got = gwo_keys.extract(path)
        assert got.to_json() == want, path.name
        # The largest joint displacement of any frame is the report's worst.
        assert abs(got.frame_error_cm.max() - got.position_max["distance_cm"]) < 1e-9


def test_arrays_have_the_shapes_and_types_stated():
    clip = gwo_keys.load(FIXTURES / "wave.bvh")
    n, c, j = clip.frames, len(clip.channel_names), len(clip.joints)
    for array, shape in [(clip.channels, (n, c)), (clip.positions(), (n, j, 3))]:
        assert array.shape == shape
        assert array.dtype == np.float64
        assert array.flags["C_CONTIGUOUS"]
    report = gwo_keys.extract(clip)
    assert report.keyframes.dtype == np.int64 and report.keyframes.flags["C_CONTIGUOUS"]
    assert report.frame_error_cm.shape == (n,) and report.frame_error_cm.dtype == np.float64
    # Units: the file is in inches (guessed), positions in m, cm and the file's own.
    assert clip.unit == "in"
    assert np.allclose(clip.positions("cm"), clip.positions("m") * 100)
    assert np.allclose(clip.positions("file") * clip.metres_per_unit, clip.positions("m"))
    assert len(clip.parents) == j and clip.parents[0] is None


def test_bytes_load_as_the_file_does():
    path = FIXTURES / "wave.bvh"
    a, b = gwo_keys.load(path), gwo_keys.load(path.read_bytes())
    assert np.array_equal(a.channels, b.channels)
    assert a.joints == b.joints and a.frame_time == b.frame_time
    assert b.path == "<bytes>"


def test_bad_input_raises_the_documented_exception():
    cases = [
        lambda: gwo_keys.load(FIXTURES / "no_such_clip.bvh"),
        lambda: gwo_keys.load(b"HIERARCHY\nROOT hips {\n"),
        lambda: gwo_keys.load(FIXTURES / "bad" / "nan_value.bvh"),
        lambda: gwo_keys.load(FIXTURES / "wave.bvh", format="fbx"),
        lambda: gwo_keys.extract(FIXTURES / "wave.bvh", method="simulated-annealing"),
        lambda: gwo_keys.extract(FIXTURES / "wave.bvh", count=3, ratio=0.1),
        lambda: gwo_keys.extract(FIXTURES / "wave.bvh", weight=2.0),
        lambda: gwo_keys.extract(FIXTURES / "wave.bvh", tolerance="1 furlong"),
        lambda: gwo_keys.extract_positions(np.zeros((10, 3)), fps=30),
        lambda: gwo_keys.extract_positions(np.full((10, 2, 3), np.nan), fps=30),
        lambda: gwo_keys.extract_positions(np.zeros((10, 2, 3)), fps=0),
        lambda: gwo_keys.extract_positions(np.zeros((10, 2, 3)), fps=30, units="furlong"),
    ]
    for case in cases:
        with pytest.raises(gwo_keys.BadInput) as err:
            case()
        message = str(err.value)
        assert message and "\n" not in message
        assert isinstance(err.value, gwo_keys.Error)


def naive_optimum(points, weight=0.3):
    """The least f = l E/Emax + (1-l) keys/N over key sets, by a shortest
    path over frames: each point lerped between keys, E the mean over
    frames of the summed squared displacement (eqs. 9-12)."""
    n = len(points)

    def cost(i, j):
        if j - i < 2:
            return 0.0
        s = (np.arange(i + 1, j) - i) / (j - i)
        lerp = points[i][None] + s[:, None, None] * (points[j] - points[i])[None]
        return float(((lerp - points[i + 1:j]) ** 2).sum())

    emax = cost(0, n - 1) / n
    best = np.full(n, np.inf)
    back = np.zeros(n, dtype=int)
    best[0] = (1 - weight) / n
    for j in range(1, n):
        for i in range(j):
            v = best[i] + weight * cost(i, j) / n / emax + (1 - weight) / n
            if v < best[j]:
                best[j], back[j] = v, i
    keys = [n - 1]
    while keys[-1] != 0:
        keys.append(back[keys[-1]])
    return best[n - 1], keys[::-1]


def test_extract_positions_optimal_is_the_naive_shortest_path():
    clips = [FIXTURES / "wave.bvh"] + [c for c in shared_clips() if c.name == "cmu_02_01_walk.bvh"]
    if len(clips) == 1:
        print(f"{SHARED} is absent: only the fixture is checked")
    for path in clips:
        clip = gwo_keys.load(path)
        points = clip.positions("m")[:150]
        report = gwo_keys.extract_positions(points, fps=1 / clip.frame_time, method="optimal")
        fitness, keys = naive_optimum(points)
        assert abs(report.fitness - fitness) < 1e-9, path.name
        assert list(report.keyframes) == keys, path.name
        # The positions were metres: the report's cm are the points' own.
        assert report.units == "m" and report.metres_per_unit == 1.0


def test_extract_positions_takes_a_count_a_tolerance_and_parents():
    t = np.linspace(0, 2 * np.pi, 200)
    points = np.stack([np.stack([np.cos(t + k), np.sin(t + k), 0.1 * k * t], axis=1) for k in range(4)], axis=1)
    r = gwo_keys.extract_positions(points, fps=60, method="optimal", count=12)
    assert r.count == 12 and len(r.keyframes) == 12
    r = gwo_keys.extract_positions(points, fps=60, method="optimal", tolerance="1cm", parents=[None, 0, 1, 2])
    assert r.position_max["distance_cm"] <= 1.0 + 1e-9
    assert r.frame_error_cm.max() <= 1.0 + 1e-9
    cm = gwo_keys.extract_positions(points * 100, fps=60, units="cm", method="optimal", tolerance="1cm")
    assert cm.count == r.count


def test_reconstruct_is_the_commands_rebuild(tmp_path):
    path = FIXTURES / "wave.bvh"
    for kwargs, flags in [({}, []), ({"per_channel": True, "ratio": 0.2, "interp": "slerp"}, [])]:
        report = gwo_keys.extract(path, **kwargs)
        keys = tmp_path / "keys.json"
        keys.write_text(report.to_json())
        out = tmp_path / "rebuilt.bvh"
        cli("reconstruct", path, "--keys", keys, "-o", out, *flags, *(["--interp", "slerp"] if kwargs else []))
        want = gwo_keys.load(out)
        got = gwo_keys.reconstruct(path, report)
        assert got.channels.shape == want.channels.shape
        # The command writes BVH text with six decimals.
        assert np.abs(got.channels - want.channels).max() < 1e-5
    # A list of frames is keys too; every frame as a key gives the clip back.
    clip = gwo_keys.load(path)
    every = gwo_keys.reconstruct(clip, list(range(clip.frames)))
    assert np.allclose(every.positions(), clip.positions(), atol=1e-9)
    with pytest.raises(gwo_keys.BadInput):
        gwo_keys.reconstruct(clip, [0, clip.frames + 5])


def test_score_is_the_commands(tmp_path):
    path = FIXTURES / "wave.bvh"
    report = gwo_keys.extract(path, count=9)
    keys = tmp_path / "keys.json"
    keys.write_text(report.to_json())
    for limit, code in [("20cm", 0), ("1cm", 4)]:
        done = run_cli("score", path, "--keys", keys, "--max-rmse", limit)
        assert done.returncode == code, done.stderr
        got = gwo_keys.score(path, report, max_rmse=limit)
        assert got.to_json() == done.stdout.strip()
        if code:
            assert done.stderr.strip() == "gwo-keys: over threshold: " + got.over_threshold
        else:
            assert got.over_threshold is None
    assert gwo_keys.score(path, report.keyframes).position_rmse == got.position_rmse


def test_extract_many_is_extract_in_input_order_with_failures_as_values(tmp_path):
    paths = [FIXTURES / n for n in VALID] + [FIXTURES / "bad" / "nan_value.bvh", tmp_path / "missing.bvh"]
    seen = []
    results = gwo_keys.extract_many(
        paths, jobs=2, progress=lambda done, total, p: seen.append((done, total)), frame_errors=True
    )
    assert len(results) == len(paths)
    assert [d for d, _ in seen] == list(range(1, len(paths) + 1)) and all(t == len(paths) for _, t in seen)
    for path, result in zip(paths, results):
        if path.parent.name == "bad" or not path.exists():
            assert isinstance(result, gwo_keys.Failure) and not result
            assert result.bad_input and str(path) in result.error
            with pytest.raises(gwo_keys.BadInput) as err:
                gwo_keys.extract(path)
            assert str(err.value) == result.error
        else:
            single = gwo_keys.extract(path)
            assert result.to_json() == single.to_json()
            assert np.array_equal(result.frame_error_cm, single.frame_error_cm)
    # extract's keywords apply to every clip; a stray one is refused.
    counted = gwo_keys.extract_many(paths[:2], count=4)
    assert [r.count for r in counted] == [4, 4]
    assert all(r.frame_error_cm is None for r in counted)
    with pytest.raises(TypeError):
        gwo_keys.extract_many(paths[:1], cout=4)


def test_a_peer_loader_reads_the_same_joint_positions():
    bvhio = pytest.importorskip("bvhio")
    clips = [FIXTURES / "wave.bvh"] + [c for c in shared_clips() if c.name in ("cmu_02_01_walk.bvh", "bandai_walk_normal_001.bvh")]
    for path in clips:
        clip = gwo_keys.load(path)
        positions = clip.positions("file")
        # The standing height, as every report gives it (bvhio computes in float32).
        height = gwo_keys.extract(clip, method="optimal", metric="channels").height_m / clip.metres_per_unit
        index = {name: k for k, name in enumerate(clip.joints)}
        hierarchy = bvhio.readAsHierarchy(str(path))
        worst = 0.0
        for frame in range(0, clip.frames, max(1, clip.frames // 40)):
            hierarchy.loadPose(frame)
            for joint, _, _ in hierarchy.layout():
                p = joint.PositionWorld
                worst = max(worst, float(np.linalg.norm(np.array([p.x, p.y, p.z]) - positions[frame, index[joint.Name]])))
        print(f"bvhio: {path.name}: {worst / height:.1e} of the height")
        assert worst < 1e-6 * height, (path.name, worst / height)


def test_ctrl_c_interrupts_a_long_call(tmp_path):
    # A clip the exact joint-position solver takes long over: the wave, 40 times over.
    text = (FIXTURES / "wave.bvh").read_text()
    head, motion = text.split("MOTION")
    rows = [l for l in motion.splitlines()[3:] if l.strip()]
    frames = 12000
    body = "\n".join(rows[k % len(rows)] for k in range(frames))
    long_clip = tmp_path / "long.bvh"
    long_clip.write_text(f"{head}MOTION\nFrames: {frames}\nFrame Time: 0.0333333\n{body}\n")
    script = (
        "import sys, time, gwo_keys\n"
        "print('start', flush=True)\n"
        "try:\n"
        f"    gwo_keys.extract({str(long_clip)!r}, method='optimal', max_gap=3000)\n"
        "    print('finished')\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
    )
    import signal
    import sys
    import time

    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "start"
    time.sleep(1.0)
    asked = time.monotonic()
    child.send_signal(signal.SIGINT)
    out, _ = child.communicate(timeout=60)
    took = time.monotonic() - asked
    assert out.strip() == "interrupted", out
    assert took < 5, f"Ctrl-C took {took:.1f} s"


def test_the_worked_example_runs():
    import sys

    done = subprocess.run(
        [sys.executable, str(ROOT / "docs" / "examples" / "python_example.py")], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert "keys keep both within" in done.stdout


def test_compare_is_the_commands():
    paths = [FIXTURES / "wave.bvh", FIXTURES / "piecewise_linear.bvh"]
    flags = ["--methods", "gwo,optimal,uniform", "--seeds", "2", "--stable"]
    got = gwo_keys.compare(paths, methods=["gwo", "optimal", "uniform"], seeds=2)
    assert got.to_json() == cli("compare", *paths, *flags, "--format", "json")
    assert got.csv().strip() == cli("compare", *paths, *flags, "--format", "csv")
    assert got.markdown().strip() == cli("compare", *paths, *flags)
    assert len(got.rows) == 2 * 3
    optimal = [r for r in got.rows if r["method"] == "optimal"]
    assert all(isinstance(r["fitness_mean"], float) and r["gap_percent_mean"] == 0 for r in optimal)
    with pytest.raises(gwo_keys.BadInput):
        gwo_keys.compare(paths, methods=["nope"])


def test_paper_is_the_commands_paper_flag():
    path = FIXTURES / "wave.bvh"
    paper = gwo_keys.extract(path, paper=True)
    assert paper.to_json() == cli("extract", path, "--paper", "--stable")
    assert paper.to_dict()["metric"] == "channels" and paper.to_dict()["angles"] == "raw"
    assert paper.to_json() != gwo_keys.extract(path).to_json()
    [many] = gwo_keys.extract_many([path], paper=True)
    assert many.to_json() == paper.to_json()
    flags = ["--methods", "gwo,optimal", "--seeds", "1", "--stable", "--format", "json"]
    got = gwo_keys.compare([path], methods=["gwo", "optimal"], seeds=1, paper=True)
    assert got.to_json() == cli("compare", path, "--paper", *flags)
    assert got.to_dict() == json.loads(cli("compare", path, "--metric", "channels", "--raw-angles", *flags))
    with pytest.raises(gwo_keys.BadInput):
        gwo_keys.extract(path, paper=True, metric="positions")
