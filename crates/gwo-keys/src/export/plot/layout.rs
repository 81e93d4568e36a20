//! The contact sheet's size: a two-line title, a grid of figure cells that
//! narrows (more columns, smaller cells) as poses are added, and a timeline
//! of fixed height, so a sheet is never taller than [`MAX_HEIGHT`].

/// Width of every sheet, pixels.
pub const WIDTH: u32 = 1020;
/// The tallest a sheet gets, pixels, at any key count.
pub const MAX_HEIGHT: u32 = 1200;
/// Height of the title (two lines) above the figures.
pub const TITLE_H: u32 = 44;
/// Height of the timeline (legend, key strip and chart), whatever the key count.
pub const TIMELINE_H: u32 = 316;
/// The most poses a sheet draws; more keys are thinned ([`thin`]).
pub const MAX_POSES: usize = 60;
/// Poses standing for per-channel keys ([`crate::cost::per_channel::ChannelKeys::key_poses`]).
pub const CHANNEL_POSES: usize = 24;
/// Height of the label under each figure (two lines), pixels.
pub const LABEL_H: u32 = 30;

/// Column counts tried, fewest (largest cells) first.
const COLUMNS: std::ops::RangeInclusive<u32> = 6..=10;
/// Cell height over width.
const ASPECT: f64 = 210.0 / 170.0;

/// Where a sheet's parts go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// Figure columns.
    pub columns: u32,
    /// Figure rows (at least one).
    pub rows: u32,
    /// One cell's width, pixels.
    pub cell_w: u32,
    /// One cell's height, pixels.
    pub cell_h: u32,
}

impl Layout {
    /// The layout of `poses` figures (at most [`MAX_POSES`]): the fewest
    /// columns whose rows fit in the room the title and timeline leave.
    pub fn of(poses: usize) -> Layout {
        let room = MAX_HEIGHT - TITLE_H - TIMELINE_H;
        let poses = poses.clamp(1, MAX_POSES) as u32;
        let fit = |columns: u32| {
            let cell_w = WIDTH / columns;
            let cell_h = (cell_w as f64 * ASPECT).round() as u32;
            Layout {
                columns,
                rows: poses.div_ceil(columns),
                cell_w,
                cell_h,
            }
        };
        COLUMNS
            .map(fit)
            .find(|l| l.rows * l.cell_h <= room)
            .unwrap_or_else(|| fit(*COLUMNS.end()))
    }

    /// Height of the figure grid.
    pub fn figures_h(&self) -> u32 {
        self.rows * self.cell_h
    }

    /// Height of the whole sheet.
    pub fn height(&self) -> u32 {
        TITLE_H + self.figures_h() + TIMELINE_H
    }
}

/// At most `max` of `keys`, evenly spread through them: the first and the
/// last, and between them the keys at evenly spaced positions in the list.
pub fn thin(keys: &[usize], max: usize) -> Vec<usize> {
    if keys.len() <= max {
        return keys.to_vec();
    }
    if max < 2 {
        return keys[..max].to_vec();
    }
    let last = keys.len() - 1;
    (0..max)
        .map(|i| keys[(i * last + (max - 1) / 2) / (max - 1)])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// From one pose to the most, the sheet stays within the bound, and
    /// the cells only shrink as poses are added.
    #[test]
    fn sheets_stay_within_the_bound_at_any_count() {
        let mut last = Layout::of(1);
        assert_eq!(
            last,
            Layout {
                columns: 6,
                rows: 1,
                cell_w: 170,
                cell_h: 210
            }
        );
        for n in 1..=500 {
            let l = Layout::of(n);
            assert!(l.height() <= MAX_HEIGHT, "{n}: {l:?}");
            assert!(l.columns * l.rows >= n.min(MAX_POSES) as u32, "{n}: {l:?}");
            assert!(l.columns * l.cell_w <= WIDTH);
            assert!(l.cell_w <= last.cell_w, "{n}");
            last = l;
        }
        // 24 poses (the per-channel strip) keep full-size cells.
        assert_eq!((Layout::of(24).columns, Layout::of(24).rows), (6, 4));
        assert_eq!(Layout::of(24).height(), 1200);
        assert_eq!((Layout::of(43).columns, Layout::of(43).rows), (9, 5));
        assert_eq!((Layout::of(60).columns, Layout::of(60).rows), (10, 6));
    }

    #[test]
    fn thinning_keeps_the_ends_and_spreads_the_rest() {
        let keys: Vec<usize> = (0..300).map(|k| 3 * k).collect();
        let kept = thin(&keys, 60);
        assert_eq!(kept.len(), 60);
        assert_eq!((kept[0], kept[59]), (0, 897));
        assert!(kept.windows(2).all(|w| w[0] < w[1]));
        let gaps: Vec<usize> = kept.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(gaps.iter().all(|&g| (12..=18).contains(&g)), "{gaps:?}");
        assert_eq!(thin(&[4, 9], 60), [4, 9]);
    }
}
