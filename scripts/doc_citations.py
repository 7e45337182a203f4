#!/usr/bin/env python3
"""Checks that docs/PAPER.md's citations are true: every `crates/...rs` file it names exists and
defines each function, type or constant named after it on the same table row (`Type::method`:
`fn method` in the file). Exit 1 with the missing ones. Usage: scripts/doc_citations.py [FILE]"""
import re, sys, pathlib

root = pathlib.Path(__file__).resolve().parent.parent
doc = root / (sys.argv[1] if len(sys.argv) > 1 else "docs/PAPER.md")
bad = []
for n, line in enumerate(doc.read_text().splitlines(), 1):
    if not line.startswith("|"):
        continue
    cell = line.rstrip("|").split("|")[-1]
    # Each `path` and the `names` after it, up to the next path.
    parts = re.split(r"`(crates/[^`]+\.rs)`", cell)
    for i in range(1, len(parts), 2):
        path, rest = parts[i], parts[i + 1]
        f = root / path
        if not f.is_file():
            bad.append(f"{doc.name}:{n}: {path} does not exist")
            continue
        src = f.read_text()
        # The names right after the path: `a`, `b`, up to the first other text.
        m = re.match(r"\s*((?:`[A-Za-z_][A-Za-z0-9_:]*`(?:,\s*)?)+)", rest)
        for name in re.findall(r"`([A-Za-z_][A-Za-z0-9_:]*)`", m.group(1) if m else ""):
            last = name.split("::")[-1]
            if "_" in name and name.islower() and "::" not in name and not re.search(r"\bfn " + last + r"\b", src):
                # a lower-case snake name: a function or a field (`d_u_true_x_m_s2`)
                if not re.search(r"\b" + last + r"\b", src):
                    bad.append(f"{doc.name}:{n}: {path} has no {name}")
                continue
            if not re.search(r"\b(fn|struct|enum|const|trait|type)\s+" + last + r"\b", src):
                bad.append(f"{doc.name}:{n}: {path} defines no {name}")
for b in bad:
    print("error: " + b)
sys.exit(1 if bad else 0)
