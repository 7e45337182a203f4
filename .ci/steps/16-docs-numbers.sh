# The docs say what the code does today: every number README.md and docs/*.md quote between
# `<!-- n: ... -->` markers equals what its source gives (`uam reproduce`'s summary.json and
# report.md, run here in about a second; the sweeps' sizes from `uam check`; the generated
# docs/RESULTS.md and docs/SEEDS.md), every function docs/PAPER.md cites exists, and no user doc,
# help text or shipped file speaks of issue numbers, work sessions, branches or dates of work
# (history is docs/CHANGELOG.md's). docs/FORMATS.md is checked by `cargo test` (uam-cli's
# `docs_formats_md_is_current`). Builds the release CLI that the later steps reuse.
step "release build of the CLI (reused by the later steps)"
cargo build --release -p uam-cli

step "docs: quoted numbers match the commands' output (scripts/doc_numbers.py --check)"
python3 scripts/doc_numbers.py --check --uam target/release/uam

step "docs: docs/PAPER.md's files and functions exist"
python3 scripts/doc_citations.py docs/PAPER.md

step "docs: no issue numbers, sessions, branches or dates of work outside docs/CHANGELOG.md"
pattern='[Ii]ssue [0-9]|this session|same branch|same session|in this session|this branch|work round|\bbranch i[0-9]|\b20[0-9]{2}-[01][0-9]-[0-3][0-9]\b'
# Everything shipped: docs, scenarios, robots, controllers, scripts, the crates' sources and tests,
# the examples, the Python package, the PX4 airframes and CI itself (but for this pattern).
if grep -rnE "$pattern" README.md docs scenarios robots controllers scripts crates examples python \
    px4 .ci Cargo.toml --include='*.md' --include='*.toml' --include='*.rs' --include='*.py' \
    --include='*.sh' --include='run' \
    | grep -v '^docs/CHANGELOG.md:' | grep -v '^\.ci/steps/16-docs-numbers\.sh:'; then
    echo "error: the lines above speak of the work's history; move it to docs/CHANGELOG.md"
    exit 1
fi
# `uam --help` and every subcommand's help: no Rust formatting.
for c in "" run reproduce compare sweep tune check dynamics fly sitl view; do
    if target/release/uam $c --help | grep -nE '\\\[|\\\]|Some\(|None\b'; then
        echo "error: uam $c --help shows Rust formatting"; exit 1
    fi
done
