// Boots a gwo-keys page from file:// with no server: the three.js modules
// (gzip'd, base64'd in window.GWO_THREE) become Blob URLs behind an import
// map, the page's payload is inflated into window.GWO_PAYLOAD, and then the
// app module (window.GWO_APP) runs. A file:// page cannot fetch its
// siblings, nor resolve relative imports from a Blob URL, hence all this.
(async () => {
  const bytes = (b64) => Uint8Array.from(atob(b64.trim()), (c) => c.charCodeAt(0));
  const inflate = (b64) =>
    new Response(new Blob([bytes(b64)]).stream().pipeThrough(new DecompressionStream('gzip'))).arrayBuffer();
  const text = async (b64) => new TextDecoder().decode(await inflate(b64));
  const url = (src) => URL.createObjectURL(new Blob([src], { type: 'text/javascript' }));
  const T = window.GWO_THREE;
  const core = url(await text(T.core));
  const three = url((await text(T.module)).replaceAll('"./three.core.min.js"', JSON.stringify(core)));
  const orbit = url(await text(T.orbit));
  const map = document.createElement('script');
  map.type = 'importmap';
  map.textContent = JSON.stringify({ imports: { three, 'three/addons/controls/OrbitControls.js': orbit } });
  document.head.append(map);
  const data = document.getElementById('gwo-data');
  if (data) window.GWO_PAYLOAD = await inflate(data.textContent);
  const app = document.createElement('script');
  app.type = 'module';
  app.textContent = window.GWO_APP;
  document.body.append(app);
})().catch((e) => {
  console.error('gwo-keys page:', e);
  document.documentElement.dataset.gwoKeysError = String(e);
});
