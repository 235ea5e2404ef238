// three.js reads jetflex's glTF export (scripts/test-gltf): headless Chromium (Debian's, driven by
// playwright-core) loads the .glb with three.js's GLTFLoader, poses its animation `motion` at time
// T with an AnimationMixer, and renders it with the file's own camera at the image's size, the
// ground and terrain hidden, on white. Its silhouette (pixels that differ from white by more than
// THRESHOLD in some channel) is compared with jetflex's own frame at T (examples/gltf_frame.rs,
// also without ground): prints one JSON line with the intersection over union of the two masks,
// and writes OUT.png, three.js | jetflex | the masks (grey: both, red: three.js only, blue: jetflex
// only). Exits 1 when the IoU is below --min-iou (default 0.9), 2 on bad use or a page error.
//
//   node three_check.mjs FILE.glb T JETFLEX.png OUT.png [--min-iou X]
import http from "node:http";
import { readFile, writeFile } from "node:fs/promises";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

const THRESHOLD = 32;
const args = process.argv.slice(2);
const minAt = args.indexOf("--min-iou");
const minIou = minAt >= 0 ? Number(args.splice(minAt, 2)[1]) : 0.9;
if (args.length !== 4 || !Number.isFinite(Number(args[1])) || !Number.isFinite(minIou)) {
  console.error("usage: node three_check.mjs FILE.glb T JETFLEX.png OUT.png [--min-iou X]");
  process.exit(2);
}
const [glbPath, tArg, jetflexPng, outPng] = args;
const here = dirname(fileURLToPath(import.meta.url));
const threeDir = join(here, "node_modules", "three");

const page = `<!doctype html><html><head><meta charset="utf-8">
<script type="importmap">{"imports":{"three":"/three/build/three.module.js","three/addons/":"/three/examples/jsm/"}}</script>
</head><body style="margin:0;background:#fff">
<script type="module">
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
const pixels = (source, w, h) => {
  const c = document.createElement("canvas");
  c.width = w; c.height = h;
  const g = c.getContext("2d");
  g.drawImage(source, 0, 0, w, h);
  return g.getImageData(0, 0, w, h);
};
window.check = async (t, threshold) => {
  const img = new Image();
  img.src = "/jetflex.png";
  await img.decode();
  const [w, h] = [img.naturalWidth, img.naturalHeight];
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.setSize(w, h);
  renderer.setClearColor(0xffffff, 1);
  document.body.appendChild(renderer.domElement);
  const gltf = await new GLTFLoader().loadAsync("/model.glb");
  const scene = gltf.scene;
  let hidden = 0;
  scene.traverse((o) => {
    if (o.name === "ground" || o.name.startsWith("terrain")) { o.visible = false; hidden++; }
  });
  scene.add(new THREE.HemisphereLight(0xffffff, 0x808080, 2.0));
  const sun = new THREE.DirectionalLight(0xffffff, 2.0);
  sun.position.set(0.45, 1.0, 0.6);
  scene.add(sun);
  const clip = gltf.animations.find((a) => a.name === "motion");
  const mixer = new THREE.AnimationMixer(scene);
  // Just after the sample at t as the file stores it (f32): a stepped channel then holds that
  // sample, not the one before it.
  if (clip) { mixer.clipAction(clip).play(); mixer.setTime(Math.fround(t) + 1e-6); }
  scene.updateMatrixWorld(true);
  const camera = gltf.cameras[0];
  if (camera.isPerspectiveCamera) camera.aspect = w / h;
  camera.updateProjectionMatrix();
  renderer.render(scene, camera);
  const a = pixels(renderer.domElement, w, h).data;
  const b = pixels(img, w, h).data;
  const out = document.createElement("canvas");
  out.width = 3 * w; out.height = h;
  const g = out.getContext("2d");
  g.drawImage(renderer.domElement, 0, 0);
  g.drawImage(img, w, 0);
  const masks = g.createImageData(w, h);
  const on = (d, i) => Math.max(255 - d[i], 255 - d[i + 1], 255 - d[i + 2]) > threshold;
  let inter = 0, union = 0, onlyThree = 0, onlyJetflex = 0;
  for (let i = 0; i < a.length; i += 4) {
    const [p, q] = [on(a, i), on(b, i)];
    if (p && q) inter++;
    if (p || q) union++;
    if (p && !q) onlyThree++;
    if (q && !p) onlyJetflex++;
    const rgb = p && q ? [110, 110, 110] : p ? [220, 40, 40] : q ? [40, 90, 220] : [255, 255, 255];
    masks.data.set([...rgb, 255], i);
  }
  g.putImageData(masks, 2 * w, 0);
  return {
    iou: union ? inter / union : 0, width: w, height: h, animated: !!clip,
    duration: clip ? clip.duration : 0, nodes: gltf.parser.json.nodes.length, hidden,
    three: inter + onlyThree, jetflex: inter + onlyJetflex, composite: out.toDataURL("image/png"),
  };
};
window.ready = true;
</script></body></html>`;

const files = {
  "/model.glb": [glbPath, "model/gltf-binary"],
  "/jetflex.png": [jetflexPng, "image/png"],
};
const server = http.createServer(async (req, res) => {
  const url = new URL(req.url, "http://localhost").pathname;
  try {
    if (url === "/favicon.ico") {
      res.writeHead(204);
      return res.end();
    }
    if (url === "/") {
      res.writeHead(200, { "content-type": "text/html" });
      return res.end(page);
    }
    if (files[url]) {
      res.writeHead(200, { "content-type": files[url][1] });
      return res.end(await readFile(files[url][0]));
    }
    if (url.startsWith("/three/") && !url.includes("..")) {
      res.writeHead(200, { "content-type": "text/javascript" });
      return res.end(await readFile(join(threeDir, url.slice("/three/".length))));
    }
  } catch (e) {
    res.writeHead(500);
    return res.end(String(e));
  }
  res.writeHead(404);
  res.end();
});
await new Promise((ok) => server.listen(0, "127.0.0.1", ok));
const { port } = server.address();
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: [
    "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist",
    "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync",
  ],
});
let code = 0;
try {
  const tab = await browser.newPage();
  const problems = [];
  tab.on("console", (m) => { if (m.type() === "error") problems.push(m.text()); });
  tab.on("pageerror", (e) => problems.push(String(e)));
  await tab.goto(`http://127.0.0.1:${port}/`);
  await tab.waitForFunction(() => window.ready === true);
  const r = await tab.evaluate(([t, th]) => window.check(t, th), [Number(tArg), THRESHOLD]);
  await writeFile(outPng, Buffer.from(r.composite.split(",")[1], "base64"));
  delete r.composite;
  console.log(JSON.stringify({ glb: glbPath, t: Number(tArg), threshold: THRESHOLD, ...r, problems }));
  if (problems.length) code = 2;
  else if (!(r.iou >= minIou)) code = 1;
} catch (e) {
  console.error(`three_check: ${e}`);
  code = 2;
} finally {
  await browser.close();
  server.close();
}
process.exit(code);
