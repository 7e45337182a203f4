# Docs the code cites are in the repository, and the paths the docs cite exist.
step "docs: citations of files outside the repository"
# The project's planning notes (PLANT.md, CONTROL.md, ...) are not in the repository: nothing may cite them.
if grep -rnE '(^|[^/a-zA-Z])(PLANT|CONTROL|EXPERIMENTS|STYLE|CRATES|PX4)\.md|\.\./shared/|/work/shared' \
    crates scripts scenarios robots docs README.md Cargo.toml; then
    echo "error: the lines above cite files that are not in the repository (cite docs/... instead)"
    exit 1
fi

step "docs: every cited docs/*.md exists"
missing=0
for d in $(grep -rhoE 'docs/[A-Za-z0-9_-]+\.md' crates scripts scenarios robots docs README.md Cargo.toml | sort -u); do
    if [ ! -f "$d" ]; then echo "error: $d is cited but does not exist"; missing=1; fi
done
[ "$missing" = 0 ]

step "docs: every repository path named in docs/*.md exists"
missing=0
for p in $(grep -ohE '`(crates|scripts|scenarios|robots|docs|assets)/[A-Za-z0-9_./{},-]*`' docs/*.md README.md | tr -d '`' | sort -u); do
    case "$p" in
        *'<'*|*'*'*) continue ;;  # patterns such as scenarios/<id>.toml or sweep/*.rs
    esac
    if [[ "$p" == *'{'* ]]; then
        # crates/x/{a,b}.rs: check each alternative.
        pre="${p%%\{*}"; rest="${p#*\{}"; alts="${rest%%\}*}"; post="${rest#*\}}"
        for a in ${alts//,/ }; do
            [ -e "$pre$a$post" ] || { echo "error: $pre$a$post named in the docs does not exist"; missing=1; }
        done
    elif [ ! -e "$p" ]; then
        echo "error: $p named in the docs does not exist"; missing=1
    fi
done
[ "$missing" = 0 ]
