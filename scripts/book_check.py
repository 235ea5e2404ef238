#!/usr/bin/env python3
"""Checks of the manual (docs/, an mdBook), run by scripts/test-book.

  --build        mdbook build docs; fails on any WARN or ERROR line mdBook prints
  --links        every relative href/src of the built HTML (docs/book) names a file inside the
                 book, and every #fragment an id of the page it points to; README.md's relative
                 links name files of the repository, and its links into docs/src/*.md#fragment
                 an id of the built page
  --run-blocks   runs every command block marked runnable (a line `<!-- runnable -->` right
                 before a ```sh fence) in README.md and the book's pages, in SUMMARY order: each
                 in a fresh scratch directory holding a copy of scenes/, with jetflex on PATH;
                 each must exit 0, and the repository's `git status` must be the same afterwards
  --self-test    the checks above against a small book with known defects (a missing page, a
                 missing anchor, a missing image, a link out of the book, a failing block): each
                 must be found, and nothing else

Written for Python 3.9+ and the standard library only: CI installs nothing for it.
"""

import argparse
import html.parser
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.parse
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MARKER = "<!-- runnable -->"
FENCE = re.compile(r"^(```+|~~~+)\s*([A-Za-z0-9_+-]*)")


def fail(msg):
    sys.stdout.flush()
    print(f"error: {msg}", file=sys.stderr)


# --- building ---------------------------------------------------------------------------------


def build(book: Path, mdbook: str = "mdbook") -> list:
    """Builds the book; returns the problems (mdBook's WARN/ERROR lines, a non-zero exit)."""
    p = subprocess.run([mdbook, "build", str(book)], capture_output=True, text=True)
    out = p.stdout + p.stderr
    problems = [l.strip() for l in out.splitlines() if re.search(r"\b(WARN|ERROR)\b", l)]
    if p.returncode != 0:
        problems.append(f"mdbook build exited {p.returncode}:\n{out}")
    return problems


# --- links ------------------------------------------------------------------------------------


class _Page(html.parser.HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.ids, self.refs = set(), []

    def handle_starttag(self, tag, attrs):
        for k, v in attrs:
            if v is None:
                continue
            if k in ("id", "name"):
                self.ids.add(v)
            if k in ("href", "src"):
                self.refs.append((tag, k, v, self.getpos()[0]))


def _external(ref: str) -> bool:
    return bool(re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", ref)) or ref.startswith("//")


def _parse(path: Path, cache: dict) -> _Page:
    if path not in cache:
        page = _Page()
        page.feed(path.read_text(encoding="utf-8", errors="replace"))
        cache[path] = page
    return cache[path]


def check_html(out: Path) -> list:
    """Every relative href/src in the built book resolves to a file inside it, and every
    #fragment to an id of its target page. Returns the problems, one line each."""
    out = out.resolve()
    problems, cache = [], {}
    for f in sorted(out.rglob("*.html")):
        if f.name == "404.html":  # its links are rooted at the site's URL, not relative
            continue
        page = _parse(f, cache)
        # dict.fromkeys: mdBook 0.5 writes each image twice (the picture and its zoomed copy)
        for tag, attr, ref, line in dict.fromkeys(page.refs):
            if _external(ref) or ref == "#":
                continue
            path, _, frag = ref.partition("#")
            path = urllib.parse.unquote(path.split("?", 1)[0])
            frag = urllib.parse.unquote(frag)
            target = f if not path else (f.parent / path).resolve()
            where = f"{f.relative_to(out)}:{line}: <{tag} {attr}=\"{ref}\">"
            if not (target == out or out in target.parents):
                problems.append(f"{where}: points outside the book ({target})")
                continue
            if target.is_dir():
                target = target / "index.html"
            if not target.is_file():
                what = "image" if tag == "img" else "file"
                problems.append(f"{where}: missing {what} {target.relative_to(out)}")
                continue
            if frag and target.suffix == ".html" and frag not in _parse(target, cache).ids:
                problems.append(f"{where}: no id \"{frag}\" in {target.relative_to(out)}")
    return problems


MD_LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")


def _outside_code(text: str):
    """(line number, line) of a markdown text, without fenced blocks and inline code spans."""
    fence = None
    for n, line in enumerate(text.splitlines(), 1):
        m = FENCE.match(line.lstrip())
        if m:
            if fence is None:
                fence = m.group(1)[0] * 3
            elif line.lstrip().startswith(fence):
                fence = None
            continue
        if fence is None:
            yield n, re.sub(r"`[^`]*`", "", line)


def check_markdown_links(md: Path, repo: Path, out: Path) -> list:
    """README.md's relative links: the file exists in the repository; a link to
    docs/src/PAGE.md#frag needs the id in the built docs/book/PAGE.html."""
    problems, cache = [], {}
    src = (repo / "docs" / "src").resolve()
    for n, line in _outside_code(md.read_text(encoding="utf-8")):
        for ref in MD_LINK.findall(line):
            if _external(ref) or ref.startswith("#"):
                continue
            path, _, frag = ref.partition("#")
            target = (md.parent / urllib.parse.unquote(path)).resolve()
            where = f"{md.relative_to(repo)}:{n}: ({ref})"
            if not target.exists():
                problems.append(f"{where}: no such file {target}")
                continue
            if frag and target.suffix == ".md" and src in target.parents:
                page = out / target.relative_to(src).with_suffix(".html")
                if target.name == "README.md":
                    page = page.with_name("index.html")
                if not page.is_file():
                    problems.append(f"{where}: the page is not in the built book ({page})")
                elif frag not in _parse(page, cache).ids:
                    problems.append(f"{where}: no id \"{frag}\" in {page.relative_to(out)}")
    return problems


# --- runnable blocks --------------------------------------------------------------------------


def summary_pages(src: Path) -> list:
    """The book's pages in SUMMARY.md's order."""
    pages = []
    for _, line in _outside_code((src / "SUMMARY.md").read_text(encoding="utf-8")):
        for ref in MD_LINK.findall(line):
            p = src / urllib.parse.unquote(ref.partition("#")[0])
            if p not in pages:
                pages.append(p)
    return pages


def runnable_blocks(md: Path) -> tuple:
    """([(line, code)], problems) of the blocks marked runnable in a markdown file. A marker
    must be followed at once by a ```sh or ```bash fence."""
    lines = md.read_text(encoding="utf-8").splitlines()
    blocks, problems = [], []
    for i, line in enumerate(lines):
        if line.strip() != MARKER:
            continue
        m = FENCE.match(lines[i + 1]) if i + 1 < len(lines) else None
        if not m or m.group(2) not in ("sh", "bash"):
            problems.append(f"{md}:{i + 1}: `{MARKER}` not followed by a ```sh or ```bash fence")
            continue
        end = next((j for j in range(i + 2, len(lines)) if lines[j].startswith(m.group(1))), None)
        if end is None:
            problems.append(f"{md}:{i + 2}: unterminated runnable block")
            continue
        blocks.append((i + 2, "\n".join(lines[i + 2 : end])))  # the fence's line
    return blocks, problems


def _git_status(repo: Path):
    p = subprocess.run(
        ["git", "-C", str(repo), "status", "--porcelain", "--untracked-files=all"],
        capture_output=True,
        text=True,
    )
    return p.stdout if p.returncode == 0 else None


def run_blocks(files: list, repo: Path, bin_dir: Path, timeout: float = 300.0, say=print) -> list:
    """Runs every runnable block of `files`; returns the problems. Each block runs under
    `bash -euo pipefail` in a fresh scratch directory holding a copy of the repository's
    scenes/, with `bin_dir` first on PATH."""
    problems, ran, t_all = [], 0, time.monotonic()
    before = _git_status(repo)
    env = dict(os.environ, PATH=f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}")
    for md in files:
        blocks, bad = runnable_blocks(md)
        problems += bad
        for line, code in blocks:
            where = f"{md.relative_to(repo) if repo in md.parents else md}:{line}"
            say(f"── {where}")
            for l in code.splitlines():
                say(f"   $ {l}")
            with tempfile.TemporaryDirectory(prefix="jetflex-book-") as tmp:
                if (repo / "scenes").is_dir():
                    shutil.copytree(repo / "scenes", Path(tmp) / "scenes")
                script = Path(tmp) / ".block.sh"
                script.write_text(code + "\n", encoding="utf-8")
                t0 = time.monotonic()
                try:
                    p = subprocess.run(
                        ["bash", "-euo", "pipefail", str(script)],
                        cwd=tmp,
                        env=env,
                        stdin=subprocess.DEVNULL,
                        capture_output=True,
                        text=True,
                        timeout=timeout,
                    )
                    rc, output = p.returncode, p.stdout + p.stderr
                except subprocess.TimeoutExpired as e:
                    rc, output = "timeout", f"(killed after {timeout:.0f} s)"
                dt = time.monotonic() - t0
            ran += 1
            if rc == 0:
                say(f"   ok in {dt:.2f} s")
            else:
                say(f"   FAILED (exit {rc}) in {dt:.2f} s; its output:")
                for l in output.splitlines()[-40:]:
                    say(f"   | {l}")
                problems.append(f"{where}: runnable block exited {rc}")
    if ran == 0:
        problems.append("no runnable blocks found: the marker or the page list is broken")
    after = _git_status(repo)
    if before is not None and after != before:
        problems.append(f"the runnable blocks changed the repository's `git status`:\n{after}")
    say(f"{ran} runnable blocks in {time.monotonic() - t_all:.1f} s")
    return problems


# --- self-test --------------------------------------------------------------------------------


def self_test(mdbook: str) -> list:
    """Builds a small book with one defect of each kind and checks that each is reported, once,
    and that the sound links and blocks are not."""
    problems = []
    with tempfile.TemporaryDirectory(prefix="jetflex-book-selftest-") as tmp:
        t = Path(tmp)
        (t / "repo" / "docs" / "src" / "img").mkdir(parents=True)
        (t / "repo" / "scenes").mkdir()
        (t / "repo" / "scenes" / "s.toml").write_text("x = 1\n")
        src = t / "repo" / "docs" / "src"
        (t / "repo" / "docs" / "book.toml").write_text('[book]\ntitle = "t"\n[build]\ncreate-missing = false\n')
        (src / "SUMMARY.md").write_text("# Summary\n\n- [A](a.md)\n- [B](b.md)\n")
        (src / "img" / "ok.png").write_bytes(b"\x89PNG\r\n\x1a\n")
        (src / "a.md").write_text(
            "# A\n\n## Sound part\n\n[b](b.md) [b's part](b.md#b-part) [here](#sound-part)"
            " ![ok](img/ok.png) [web](https://example.org/x.md)\n\n"
            "[gone](gone.md) [no anchor](b.md#nope) ![lost](img/lost.png) [out](../../scenes/s.toml)\n"
        )
        (src / "b.md").write_text(
            "# B\n\n## B part\n\n<!-- runnable -->\n```sh\ntest -f scenes/s.toml\necho ok > out.txt\n```\n\n"
            "<!-- runnable -->\n```sh\nfalse\n```\n\n<!-- runnable -->\ntext, not a fence\n\n"
            "```sh\nfalse  # not marked: not run\n```\n\n<!-- runnable -->\n```text\nnot a command\n```\n"
        )
        (t / "repo" / "README.md").write_text(
            "# R\n\n[ok](docs/src/b.md#b-part) [bad anchor](docs/src/b.md#none) [missing](docs/x.md)"
            " `[in code](nowhere.md)`\n"
        )
        book = t / "repo" / "docs"
        # mdBook 0.5.4 logs a missing {{#include}} as an ERROR and still exits 0
        (src / "c.md").write_text("# C\n\n{{#include missing.md}}\n")
        (src / "SUMMARY.md").write_text("# Summary\n\n- [A](a.md)\n- [B](b.md)\n- [C](c.md)\n")
        got = build(book, mdbook)
        if not any("missing.md" in p for p in got):
            problems.append(f"self-test: a missing include should fail the build: {got}")
        (src / "c.md").unlink()
        (src / "SUMMARY.md").write_text("# Summary\n\n- [A](a.md)\n- [B](b.md)\n")
        got = build(book, mdbook)
        if got:
            problems.append(f"self-test: the small book should build cleanly: {got}")
            return problems
        out = book / "book"
        found = check_html(out)
        expect = {
            "a.html": ["missing file gone.html", 'no id "nope" in b.html', "missing image img/lost.png",
                       "points outside the book"],
        }
        # print.html repeats a.md's links; only a.html's count
        found_a = [p for p in found if p.startswith("a.html:")]
        for want in expect["a.html"]:
            if sum(want in p for p in found_a) != 1:
                problems.append(f"self-test: expected one `{want}` in a.html, found: {found_a}")
        if len(found_a) != len(expect["a.html"]):
            problems.append(f"self-test: a.html should have exactly 4 problems: {found_a}")
        if any(p.startswith("b.html:") for p in found):
            problems.append(f"self-test: b.html has no defects, but: {found}")
        md = check_markdown_links(t / "repo" / "README.md", t / "repo", out)
        if len(md) != 2 or not any('no id "none"' in p for p in md) or not any("docs/x.md" in p for p in md):
            problems.append(f"self-test: README.md should have 2 problems (anchor, file): {md}")
        before = subprocess.run(["git", "init", "-q", str(t / "repo")], capture_output=True)
        if before.returncode == 0:
            subprocess.run(["git", "-C", str(t / "repo"), "add", "-A"], capture_output=True)
        run = run_blocks([src / "b.md"], t / "repo", t, timeout=60, say=lambda *_: None)
        if not (len(run) == 3 and any("b.md:12: runnable block exited 1" in p for p in run)
                and sum("not followed by a ```sh" in p for p in run) == 2):
            problems.append(f"self-test: b.md should have a failing block and two bad markers: {run}")
        if before.returncode == 0:  # a block that writes into the repository is caught
            (src / "c.md").write_text(f"<!-- runnable -->\n```sh\ntouch '{t / 'repo' / 'stray'}'\n```\n")
            run = run_blocks([src / "c.md"], t / "repo", t, timeout=60, say=lambda *_: None)
            if len(run) != 1 or "changed the repository's `git status`" not in run[0]:
                problems.append(f"self-test: a block writing into the repository should fail: {run}")
    return problems


# --- main -------------------------------------------------------------------------------------


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", action="store_true")
    ap.add_argument("--links", action="store_true")
    ap.add_argument("--run-blocks", action="store_true")
    ap.add_argument("--self-test", action="store_true")
    ap.add_argument("--mdbook", default="mdbook")
    ap.add_argument("--bin-dir", default=str(ROOT / "target" / "release"))
    a = ap.parse_args()
    docs, out = ROOT / "docs", ROOT / "docs" / "book"
    problems = []
    if a.self_test:
        t0 = time.monotonic()
        got = self_test(a.mdbook)
        problems += got
        print(f"self-test of the checks: {'ok' if not got else 'FAILED'} in {time.monotonic() - t0:.1f} s")
    if a.build:
        t0 = time.monotonic()
        got = build(docs, a.mdbook)
        problems += got
        print(f"mdbook build docs: {'ok' if not got else 'FAILED'} in {time.monotonic() - t0:.1f} s")
    if a.links:
        got = check_html(out) + check_markdown_links(ROOT / "README.md", ROOT, out)
        problems += got
        n = len(list(out.rglob("*.html")))
        print(f"links and images of {n} pages and README.md: {'ok' if not got else 'FAILED'}")
    if a.run_blocks:
        files = [ROOT / "README.md"] + summary_pages(docs / "src")
        problems += run_blocks(files, ROOT, Path(a.bin_dir))
    for p in problems:
        fail(p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
