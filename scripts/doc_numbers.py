#!/usr/bin/env python3
"""The numbers README.md and docs/*.md quote, from the files the shipped commands write.

A quoted number is written between markers that say where it comes from:

    the doors open <!-- n: s['door-95cm']['door_angle_deg'] ; .1f -->31.2<!-- /n --> deg

The expression before `;` is Python over:
  s[EXPERIMENT][FIELD]   summary.json of each experiment of `uam reproduce` (run once, about 1 s);
  report                 {'passed': N, 'total': M} from its report.md;
  runs(NAME)             the number of runs of scenarios/sweeps/NAME.toml (`uam check`);
  run(FILE, TOML)        summary.json of `uam run` on a copy of the scenario FILE with the TOML
                         text appended (a variant the docs quote; a run takes well under a second);
  grab(FILE, REGEX)      group 1 of REGEX in a generated file (docs/RESULTS.md, docs/SEEDS.md, ...),
                         as a number if it reads as one;
and the text after `;` is a format spec (`.1f`, `d`, empty: as is).

  scripts/doc_numbers.py --check   # CI: exit 1 listing every quoted number that differs
  scripts/doc_numbers.py --write   # rewrite the quoted numbers in place

Options: --uam PATH (default $UAM, else $CARGO_TARGET_DIR/release/uam, else target/release/uam);
--reproduce DIR (an existing `uam reproduce --out DIR` to read instead of running it).
docs/CHANGELOG.md is history and is left alone.
"""
import argparse, json, os, pathlib, re, subprocess, sys, tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
MARK = re.compile(r"<!-- n: (.*?) -->(.*?)<!-- /n -->", re.S)


def default_uam():
    if os.environ.get("UAM"):
        return os.environ["UAM"]
    target = os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target"))
    return os.path.join(target, "release", "uam")


class Sources:
    def __init__(self, uam, reproduce_dir):
        self.uam, self.dir, self._s, self._runs, self._run = uam, reproduce_dir, None, {}, {}

    def _reproduce(self):
        if self._s is None:
            d = self.dir
            if d is None:
                d = tempfile.mkdtemp(prefix="doc-numbers-")
                subprocess.run([self.uam, "reproduce", "--out", d], check=True, cwd=ROOT,
                               stdout=subprocess.DEVNULL)
            d = pathlib.Path(d)
            self._s = {p.parent.name: json.loads(p.read_text()) for p in d.glob("*/summary.json")}
            m = re.search(r"\*\*(\d+) of (\d+) observations pass", (d / "report.md").read_text())
            self._report = {"passed": int(m.group(1)), "total": int(m.group(2))}
        return self._s

    @property
    def s(self):
        return self._reproduce()

    @property
    def report(self):
        self._reproduce()
        return self._report

    def runs(self, name):
        if name not in self._runs:
            out = subprocess.run([self.uam, "check", f"scenarios/sweeps/{name}.toml"], cwd=ROOT,
                                 capture_output=True, text=True, check=True).stdout
            self._runs[name] = int(re.search(r"\(sweep: (\d+) runs", out).group(1))
        return self._runs[name]

    def run(self, scenario, extra=""):
        key = (scenario, extra)
        if key not in self._run:
            src = ROOT / scenario
            # The robot path is relative to the scenario's file: absolute in the copy.
            text = re.sub(r'^(robot\s*=\s*")([^"/][^"]*)"',
                          lambda m: f'{m.group(1)}{(src.parent / m.group(2)).resolve()}"',
                          src.read_text(), flags=re.M)
            with tempfile.TemporaryDirectory(prefix="doc-numbers-run-") as d:
                copy = pathlib.Path(d) / src.name
                copy.write_text(text + "\n" + extra + "\n")
                subprocess.run([self.uam, "run", str(copy), "--out", f"{d}/out"], check=True,
                               cwd=ROOT, stdout=subprocess.DEVNULL)
                self._run[key] = json.loads((pathlib.Path(d) / "out" / "summary.json").read_text())
        return self._run[key]

    @staticmethod
    def grab(file, regex):
        text = (ROOT / file).read_text()
        m = re.search(regex, text)
        if not m:
            raise ValueError(f"{file}: no match for {regex!r}")
        v = m.group(1)
        try:
            return int(v)
        except ValueError:
            try:
                return float(v)
            except ValueError:
                return v


class Lazy(dict):
    """Evaluation namespace whose names are computed on first use."""

    def __init__(self, src):
        super().__init__(runs=src.runs, grab=src.grab, run=src.run)
        self.src = src

    def __missing__(self, k):
        if k in ("s", "report"):
            return getattr(self.src, k)
        raise KeyError(k)


def docs():
    yield ROOT / "README.md"
    for p in sorted((ROOT / "docs").glob("*.md")):
        if p.name != "CHANGELOG.md":
            yield p


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--check", action="store_true")
    g.add_argument("--write", action="store_true")
    ap.add_argument("--uam", default=default_uam())
    ap.add_argument("--reproduce", default=None)
    a = ap.parse_args()
    src = Sources(a.uam, a.reproduce)
    ns = Lazy(src)
    bad, n = [], 0
    for path in docs():
        text = path.read_text()

        def sub(m):
            nonlocal n
            n += 1
            expr, _, fmt = m.group(1).rpartition(";")
            if not expr:
                expr, fmt = fmt, ""
            value = eval(expr.strip(), {}, ns)  # noqa: S307 (the repository's own docs)
            new = format(value, fmt.strip())
            if new != m.group(2):
                line = text[: m.start()].count("\n") + 1
                bad.append(f"{path.relative_to(ROOT)}:{line}: {m.group(2)!r} should be {new!r} "
                           f"({expr.strip()})")
            return m.group(0).replace(f"-->{m.group(2)}<!--", f"-->{new}<!--")

        new_text = MARK.sub(sub, text)
        if a.write and new_text != text:
            path.write_text(new_text)
    if a.write:
        print(f"doc_numbers: {n} quoted numbers, {len(bad)} rewritten")
        for b in bad:
            print("  " + b)
        return 0
    for b in bad:
        print("error: " + b)
    print(f"doc_numbers: {n} quoted numbers checked, {len(bad)} differ")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
