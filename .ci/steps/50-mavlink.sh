# MAVLink interop (issue 14): pymavlink and MAVSDK-Python (independent MAVLink implementations)
# drive `uam sitl`; signing good / wrong / missing key; `uam fly` against `uam sitl` pushes the
# 42 kg cart and opens the 95 cm door (checked from the sitl's summary.json), both inner loops.
# The receive-path fuzz runs in `cargo test` (crates/uam-mavlink/tests/fuzz.rs).
ci_venv pymavlink mavsdk
cargo build -p uam-cli
export MAVLINK20=1
py=.venv-ci/bin/python
out=target/ci-mavlink
mkdir -p "$out"

# Start a sitl on PORT with extra args, run a command, stop the sitl (SIGINT: it writes its files).
with_sitl() {
    local port=$1 dir=$2; shift 2
    local extra=()
    while [ "$1" != "--" ]; do extra+=("$1"); shift; done; shift
    rm -rf "$dir"
    target/debug/uam sitl scenarios/cart-42kg.toml --mavlink "udpin:127.0.0.1:$port" --out "$dir" \
        --duration-s 300 "${extra[@]+"${extra[@]}"}" > "$dir.log" 2>&1 &
    local pid=$!
    sleep 1
    local rc=0
    "$@" || rc=$?
    kill -INT "$pid"; wait "$pid" || rc=1
    return $rc
}

step "pymavlink drives uam sitl"
with_sitl 14701 "$out/pymavlink" -- $py scripts/mavlink_interop.py flight 14701

step "signing: good, wrong and missing key (pymavlink)"
key=$(python3 -c "import secrets; print(secrets.token_hex(32))")
echo "$key" > "$out/key.hex"
with_sitl 14702 "$out/signing" --signing-key "$out/key.hex" -- $py scripts/mavlink_interop.py signing 14702 "$key"

step "MAVSDK-Python drives uam sitl"
with_sitl 14703 "$out/mavsdk" -- $py scripts/mavsdk_interop.py 14703

step "uam fly against uam sitl: cart 42 kg and door 95 cm, paper's inner loop (must pass; the cart's contact fraction and the door's angle are reported)"
UAM=target/debug/uam scripts/fly_sitl.sh scenarios/cart-42kg.toml dob 14704 "$out/cart-dob"
$py scripts/check_fly.py "$out/cart-dob" cart --contact-report-only
UAM=target/debug/uam scripts/fly_sitl.sh scenarios/door-95cm.toml dob 14705 "$out/door-dob"
$py scripts/check_fly.py "$out/door-dob" door --moved-report-only

step "uam fly against uam sitl with the PX4-style inner loop (reported, not required)"
UAM=target/debug/uam scripts/fly_sitl.sh scenarios/cart-42kg.toml px4 14706 "$out/cart-px4" || true
$py scripts/check_fly.py "$out/cart-px4" cart --report-only
