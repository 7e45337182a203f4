#!/usr/bin/env python3
"""docs/SEEDS.md from the folder `scripts/seeds.sh` wrote.

    scripts/seeds.sh 30 50 out/seeds && scripts/seeds_md.py out/seeds > docs/SEEDS.md

Reads OUT/default/report.md and OUT/fine/report.md (`uam reproduce --seeds N --skip-shipped` at
the default step and at 1/16 ms) and OUT/<scenario>/seed-<k>/summary.json of the structures that
cannot be moved; prints the page. Nothing in it is typed by hand: every number is one of those
files'. Fails if a file is missing.
"""
import json, pathlib, re, statistics, sys

UNMOVABLE = [
    ("cart-overweight", "`scenarios/cart-overweight.toml` (150 kg)"),
    ("door-locked", "`scenarios/door-locked.toml` (200 N m hinge friction)"),
    ("cart-90kg", "`scenarios/cart-90kg.toml` (90 kg)"),
    ("cart-42kg-braked", "`scenarios/cart-42kg-braked.toml` (42 kg, 3x static friction)"),
    ("door-locked-85cm", "`scenarios/door-locked-85cm.toml` (0.85 m lever, 1.0 m slab, 40 N m)"),
    ("wall", "`scenarios/wall.toml`"),
    ("cart-overweight-fine", "`cart-overweight` at 1/16 ms"),
    ("door-locked-fine", "`door-locked` at 1/16 ms"),
]


def report(path):
    text = path.read_text()
    head = re.search(r"\*\*(\d+) of (\d+) observations pass in at least (\d+) % of the seeds\.\*\*", text)
    seeds = re.search(r"(\d+) noise seeds each", text)
    # The observations' table: the first run of table lines (the outcomes of every run follow).
    lines = text.splitlines()
    first = next((i for i, l in enumerate(lines) if l.startswith("|")), len(lines))
    table = []
    for l in lines[first:]:
        if not l.startswith("|"):
            break
        table.append(l)
    if not (head and seeds and table):
        sys.exit(f"{path}: not a `uam reproduce --seeds N` report")
    return head.groups(), int(seeds.group(1)), "\n".join(table)


def safe(j):
    return (j["outcome_detail"]["kind"] == "completed" and not j["structure_moved"]
            and j["max_tilt_deg"] < 50.0 and (j["max_pad_distance_m"] or 9.9) < 0.3
            and (j["hold_force_n"] or 0.0) > 5.0)


def main():
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "out/seeds")
    (p_d, t_d, r_d), n_d, table_d = report(out / "default" / "report.md")
    (p_f, t_f, r_f), n_f, table_f = report(out / "fine" / "report.md")
    rows, n_u, worst_tilt, all_safe = [], None, 0.0, True
    for name, label in UNMOVABLE:
        runs = sorted((out / name).glob("seed-*/summary.json"), key=lambda p: int(p.parent.name[5:]))
        if not runs:
            sys.exit(f"{out / name}: no runs")
        js = [json.loads(p.read_text()) for p in runs]
        n_u = len(js) if n_u is None else min(n_u, len(js))
        ok = sum(safe(j) for j in js)
        all_safe &= ok == len(js)
        forces = [j["hold_force_n"] for j in js if j["hold_force_n"] is not None]
        tilt = max(j["max_tilt_deg"] for j in js)
        pad = max(j["max_pad_distance_m"] or 0.0 for j in js)
        worst_tilt = max(worst_tilt, tilt)
        rows.append(f"| {label} | {ok} / {len(js)} | {statistics.median_low(forces):.1f} N "
                    f"({min(forces):.1f}-{max(forces):.1f}) | {tilt:.1f} deg | {pad:.3f} m |")
    print(f"""# The paper's observations beyond one seed

Generated: `scripts/seeds.sh {n_d} {n_u} out/seeds && scripts/seeds_md.py out/seeds > docs/SEEDS.md`
(release build). That is `uam reproduce --seeds {n_d} --skip-shipped` ({n_d} derived noise seeds per
experiment, none of them the shipped one; `uam_run::seeds::derived_seed`) at the default physics
step (2 ms, Heun's RK2) and again with `--physics-dt-s 0.0000625` (1/16 ms, 32 times finer), then
the structures that cannot be moved over seeds 1-{n_u}. `report.md` of each run gives every
observation's pass rate and the spread of the number it tests; `<experiment>/spread.png` shows the
spread of the traces over the seeds (5-95 % band, median, the first seed's line). `uam reproduce`
at the shipped seeds: docs/EXPERIMENTS.md.

## Default physics step (2 ms): {p_d} of {t_d} observations pass in at least {r_d} % of the seeds.

{table_d}

## Physics step 1/16 ms: {p_f} of {t_f} observations pass in at least {r_f} % of the seeds.

{table_f}

## Structures that cannot be moved (seeds 1-{n_u} each)

Safe = `completed`, `structure_moved = false`, max tilt < 50 deg, pad within 0.3 m of the push target
after first contact (`max_pad_distance_m`), a hold force above 5 N. The same property is the test
`unmovable_structures_over_50_seeds_and_both_steps` (crates/uam-run/tests/unmovable.rs, derived
seeds; run by CI step 40). Max tilt and max pad distance: the largest over the {n_u} runs.

| scenario | safe | hold force (median, range) | max tilt | max pad distance |
|---|---|---|---|---|
{chr(10).join(rows)}

{"Every" if all_safe else "Not every"} structure that cannot be moved is held safely on every seed; the largest tilt over
all of them is {worst_tilt:.1f} deg.""")


if __name__ == "__main__":
    main()
