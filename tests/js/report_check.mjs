// A report.html in Debian's headless Chromium (playwright-core), offline (scripts/test-report):
// opens the page from its file, refuses every request that is not the page itself or a data:
// URI (the page must need no network and no file beside it to show), and checks that every
// image decoded (a broken one has no natural width), that no video failed, and that the console
// printed no error. Prints one JSON line (images, videos, headings, requests refused, console
// errors) and writes a screenshot of the page's first 2400 pixels to OUT.png. Exits 1 when a
// check fails, 2 on bad use.
//
//   node report_check.mjs report.html OUT.png
import { resolve } from "node:path";
import { pathToFileURL } from "node:url";
import { chromium } from "playwright-core";

const [page, out] = process.argv.slice(2);
if (!page || !out) {
  console.error("usage: node report_check.mjs report.html OUT.png");
  process.exit(2);
}
const url = pathToFileURL(resolve(page)).href;
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
  ],
});
let code = 0;
try {
  const context = await browser.newContext({ viewport: { width: 1200, height: 900 } });
  const tab = await context.newPage();
  const refused = [];
  const errors = [];
  await tab.route("**/*", (route) => {
    const u = route.request().url();
    if (u === url || u.startsWith("data:")) return route.continue();
    refused.push(u);
    return route.abort();
  });
  tab.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  tab.on("pageerror", (e) => errors.push(String(e)));
  await tab.goto(url, { waitUntil: "load" });
  const r = await tab.evaluate(async () => {
    const images = [...document.images];
    await Promise.all(images.map((i) => i.decode().catch(() => {})));
    const videos = [...document.querySelectorAll("video")];
    await Promise.all(videos.map((v) => v.readyState >= 1 || v.error ? null : new Promise((ok) => {
      v.addEventListener("loadedmetadata", ok, { once: true });
      v.addEventListener("error", ok, { once: true });
      setTimeout(ok, 5000);
    })));
    return {
      title: document.title,
      headings: [...document.querySelectorAll("h1,h2")].map((h) => h.textContent),
      images: images.length,
      broken: images.filter((i) => !(i.complete && i.naturalWidth > 0)).map((i) => i.alt),
      videos: videos.length,
      failedVideos: videos.filter((v) => v.error).map((v) => `${v.title}: ${v.error.code}`),
      tables: document.querySelectorAll("table").length,
      rows: document.querySelectorAll("tr").length,
      command: document.querySelector(".command code")?.textContent ?? null,
      text: document.body.innerText.length,
    };
  });
  await tab.screenshot({ path: out, clip: { x: 0, y: 0, width: 1200, height: Math.min(2400, await tab.evaluate(() => document.body.scrollHeight)) } });
  console.log(JSON.stringify({ page, ...r, refused, errors }));
  if (r.broken.length || r.failedVideos.length || refused.length || errors.length || !r.command) code = 1;
} catch (e) {
  console.error(`report_check: ${e}`);
  code = 2;
} finally {
  await browser.close();
}
process.exit(code);
