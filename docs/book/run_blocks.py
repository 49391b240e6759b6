#!/usr/bin/env python3
"""Runs the user guide's shell and Python blocks, in the book's order, as a reader would.

Every fenced block of every chapter listed in src/SUMMARY.md is one of:

- ``sh``: run by bash (``set -euo pipefail``); the working directory and the exported
  environment carry over to the next block, so ``cd`` and ``. venv/bin/activate`` act as they
  do in the reader's terminal.
- ``python``: run in one interpreter per chapter (the ``python`` on the shell's PATH then, so
  the venv the guide made), its names kept from block to block, in the shell's directory.
- ``toml,file=NAME``: written to NAME in the shell's directory (a model or tolerance file
  that a later block reads).
- ``text,output``: what the block before it prints; each of its lines must appear in that
  output, in order (a ``…`` in a line stands for any text, a line that is only ``…`` for
  any number of lines).
- ``rust``: left to ``mdbook test``.

Any other block is refused: the guide shows nothing that this script does not run. The first
block that fails stops the run (the later ones build on it) with its output.

The reader's home is a fresh directory (HOME is set to it; cargo's and rustup's homes and
pip's cache stay the machine's), and ``cargo install`` installs below it, so the guide's
commands leave nothing behind. The first block starts in the repository's root.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

FENCE = re.compile(r"^(\s*)(```+|~~~+)\s*(.*)$")
MARKER = "\x00ema-book-block-done "
# A block that runs longer than this has hung (the longest, a cold build, takes minutes).
SHELL_TIMEOUT_S = 1800


@dataclass
class Block:
    chapter: str
    line: int
    kind: str
    attributes: dict = field(default_factory=dict)
    flags: set = field(default_factory=set)
    text: str = ""

    def where(self) -> str:
        return f"{self.chapter}:{self.line}"


def chapters(book: Path) -> list[Path]:
    """The chapters in the order SUMMARY.md lists them."""
    summary = (book / "src" / "SUMMARY.md").read_text(encoding="utf-8")
    return [book / "src" / link for link in re.findall(r"\]\(([^)]+\.md)\)", summary)]


def blocks(path: Path, book: Path) -> list[Block]:
    found, current, fence = [], None, None
    name = str(path.relative_to(book))
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        match = FENCE.match(line)
        if current is None:
            if match:
                fence = match.group(2)
                words = [w for w in re.split(r"[,\s]+", match.group(3).strip()) if w]
                kind = words[0] if words else "rust"
                attributes = dict(w.split("=", 1) for w in words[1:] if "=" in w)
                flags = {w for w in words[1:] if "=" not in w}
                current = Block(name, number, kind, attributes, flags)
        elif match and match.group(2).startswith(fence) and not match.group(3).strip():
            found.append(current)
            current = None
        else:
            current.text += line + "\n"
    if current is not None:
        raise SystemExit(f"{name}:{current.line}: a block that is never closed")
    return found


def broken_links(path: Path) -> list[str]:
    """The relative links of a chapter whose file does not exist (the reference docs are
    files of the repository, linked from the chapters by relative path)."""
    text = path.read_text(encoding="utf-8")
    broken = []
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        target = target.split("#", 1)[0]
        if not target or re.match(r"^[a-z]+:", target):
            continue
        if not (path.parent / target).exists():
            broken.append(target)
    return broken


def check_output(expected: str, actual: str) -> str | None:
    """None if every line of `expected` appears in `actual` in order, else what is missing."""
    lines = [" ".join(line.split()) for line in actual.splitlines()]
    position = 0
    for wanted in expected.splitlines():
        wanted = " ".join(wanted.split())
        if not wanted or wanted == "…":
            continue
        pattern = re.compile(
            "^" + ".*".join(re.escape(part.strip()) for part in wanted.split("…")) + "$"
        )
        for index in range(position, len(lines)):
            if pattern.match(lines[index]):
                position = index + 1
                break
        else:
            return f"the line `{wanted}` is not in the output (after line {position})"
    return None


class Shell:
    """bash blocks whose working directory and exported environment carry over."""

    def __init__(self, cwd: Path, env: dict[str, str], state: Path) -> None:
        self.cwd, self.env, self.state = cwd, env, state

    def run(self, code: str) -> tuple[int, str, str]:
        script = self.state / "block.sh"
        cwd_file, env_file = self.state / "cwd", self.state / "env"
        script.write_text(
            "set -euo pipefail\n"
            f"trap 'pwd > {cwd_file}; env -0 > {env_file}' EXIT\n" + code,
            encoding="utf-8",
        )
        try:
            done = subprocess.run(
                ["bash", "--noprofile", "--norc", str(script)],
                cwd=self.cwd,
                env=self.env,
                capture_output=True,
                text=True,
                stdin=subprocess.DEVNULL,
                timeout=SHELL_TIMEOUT_S,
            )
        except subprocess.TimeoutExpired as expired:
            out = expired.stdout or b""
            out = out.decode(errors="replace") if isinstance(out, bytes) else out
            return 124, out, f"still running after {SHELL_TIMEOUT_S} s"
        if done.returncode == 0:
            self.cwd = Path(cwd_file.read_text(encoding="utf-8").strip())
            pairs = env_file.read_bytes().decode("utf-8").split("\0")
            self.env = dict(p.split("=", 1) for p in pairs if "=" in p)
            # bash's own variables, not the reader's.
            for name in ("SHLVL", "_", "OLDPWD", "PWD"):
                self.env.pop(name, None)
        return done.returncode, done.stdout, done.stderr


WORKER = r"""
import contextlib, io, json, os, sys, traceback
names = {"__name__": "__main__"}
reply = sys.stdout
for request in sys.stdin:
    request = json.loads(request)
    os.chdir(request["cwd"])
    out, err, ok = io.StringIO(), io.StringIO(), True
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            exec(compile(request["code"], request["where"], "exec"), names)
        except BaseException:
            ok = False
            traceback.print_exc()
    reply.write(MARKER + json.dumps({"ok": ok, "out": out.getvalue(), "err": err.getvalue()}) + "\n")
    reply.flush()
"""


class Python:
    """One interpreter for a chapter's Python blocks, started with the shell's environment."""

    def __init__(self, env: dict[str, str]) -> None:
        python = shutil.which("python", path=env.get("PATH")) or shutil.which(
            "python3", path=env.get("PATH")
        )
        if python is None:
            raise SystemExit("no python on the guide's PATH")
        self.process = subprocess.Popen(
            [python, "-u", "-c", f"MARKER = {MARKER!r}\n" + WORKER],
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )

    def run(self, code: str, cwd: Path, where: str) -> tuple[int, str, str]:
        request = {"code": code, "cwd": str(cwd), "where": where}
        assert self.process.stdin and self.process.stdout
        self.process.stdin.write(json.dumps(request) + "\n")
        self.process.stdin.flush()
        stray = []
        for line in self.process.stdout:
            if line.startswith(MARKER):
                answer = json.loads(line[len(MARKER) :])
                return (0 if answer["ok"] else 1), answer["out"], "".join(stray) + answer["err"]
            stray.append(line)
        return 1, "", "".join(stray) + "the Python interpreter ended"

    def close(self) -> None:
        if self.process.stdin:
            self.process.stdin.close()
        self.process.wait(timeout=60)


def sandbox(work: Path) -> dict[str, str]:
    """The reader's environment: a fresh home, the machine's toolchains and caches."""
    real_home = Path(os.environ.get("HOME", "/root"))
    home = work / "home"
    install_root = home / ".local"
    (install_root / "bin").mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.update(
        HOME=str(home),
        CARGO_HOME=os.environ.get("CARGO_HOME", str(real_home / ".cargo")),
        RUSTUP_HOME=os.environ.get("RUSTUP_HOME", str(real_home / ".rustup")),
        CARGO_INSTALL_ROOT=str(install_root),
        PIP_CACHE_DIR=os.environ.get("PIP_CACHE_DIR", str(real_home / ".cache" / "pip")),
        PATH=f"{install_root / 'bin'}:{os.environ.get('PATH', '')}",
        PIP_DISABLE_PIP_VERSION_CHECK="1",
        CARGO_TERM_COLOR="never",
        NO_COLOR="1",
    )
    env.pop("VIRTUAL_ENV", None)
    return env


def indent(text: str) -> str:
    return "".join(f"    {line}\n" for line in text.rstrip("\n").splitlines())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--book", type=Path, default=Path(__file__).resolve().parent)
    parser.add_argument("--work", type=Path, help="the reader's directory (default: a temporary one)")
    parser.add_argument("--keep", action="store_true", help="keep the temporary directory")
    args = parser.parse_args()
    book = args.book.resolve()
    repository = book.parent.parent

    work = args.work.resolve() if args.work else Path(tempfile.mkdtemp(prefix="ema-book-"))
    state = work / ".runner"
    state.mkdir(parents=True, exist_ok=True)
    shell = Shell(repository, sandbox(work), state)
    passed, started = 0, time.monotonic()
    failure = None
    previous_output = None
    try:
        for chapter in chapters(book):
            python = None
            print(f"== {chapter.relative_to(book)}", flush=True)
            broken = broken_links(chapter)
            if broken:
                failure = (Block(str(chapter.relative_to(book)), 0, "link"),
                           "links to files that do not exist: " + ", ".join(broken), "")
                break
            for block in blocks(chapter, book):
                began = time.monotonic()
                if block.kind == "rust":
                    continue
                if block.kind == "text" and "output" in block.flags:
                    if previous_output is None:
                        failure = (block, "an output block with no block before it", "")
                        break
                    missing = check_output(block.text, previous_output)
                    if missing:
                        failure = (block, missing, previous_output)
                        break
                    print(f"-- {block.where()} output: as printed", flush=True)
                    passed += 1
                    continue
                if block.kind == "toml" and "file" in block.attributes:
                    target = shell.cwd / block.attributes["file"]
                    target.write_text(block.text, encoding="utf-8")
                    print(f"-- {block.where()} wrote {block.attributes['file']}", flush=True)
                    passed += 1
                    previous_output = None
                    continue
                if block.kind == "sh":
                    print(f"-- {block.where()} sh\n{indent(block.text)}", end="", flush=True)
                    code, out, err = shell.run(block.text)
                elif block.kind == "python":
                    print(f"-- {block.where()} python\n{indent(block.text)}", end="", flush=True)
                    python = python or Python(shell.env)
                    code, out, err = python.run(block.text, shell.cwd, block.where())
                else:
                    failure = (block, f"a `{block.kind}` block: this script runs sh, python, "
                               "toml,file=NAME and text,output blocks only", "")
                    break
                print(indent(out), end="")
                print(f"   ({time.monotonic() - began:.1f} s)", flush=True)
                if code != 0:
                    failure = (block, f"exit status {code}", err)
                    break
                passed += 1
                previous_output = out
            if python:
                python.close()
            if failure:
                break
    finally:
        if args.work is None and not args.keep and failure is None:
            shutil.rmtree(work, ignore_errors=True)

    elapsed = time.monotonic() - started
    if failure:
        block, why, detail = failure
        print(f"\nFAILED {block.where()} ({block.kind}): {why}\n{indent(detail)}", file=sys.stderr)
        print(f"(the reader's directory is kept: {work})", file=sys.stderr)
    print(f"book blocks in {elapsed:.0f} s")
    print(f"{passed} passed, {1 if failure else 0} failed")
    return 1 if failure else 0


if __name__ == "__main__":
    sys.exit(main())
