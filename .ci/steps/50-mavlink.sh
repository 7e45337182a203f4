# MAVLink interop: pymavlink and MAVSDK-Python (independent MAVLink implementations)
# drive `uam sitl` over UDP, pymavlink also over TCP; signing good / wrong / missing key; `uam fly`
# against `uam sitl` pushes the 42 kg cart and opens the 95 cm door with the paper's inner loop,
# every must-show number enforced from the sitl's summary.json (cart >= 0.3 m, door >= 15 deg,
# tilt < 50 deg, contact >= 0.9 of the pushing phase); the stock PX4-style inner loop on the cart
# is reported only. The receive-path fuzz runs in `cargo test` (crates/uam-mavlink/tests/fuzz.rs).
# Release build (step 40 built it already; the sitl is real time, and the release build keeps it far
# from the machine's limits). 161 s on the loaded 2-core machine, with the venv made (docs/FLYING.md).
ci_venv pymavlink mavsdk
cargo build --release -p uam-cli
export MAVLINK20=1
py=.venv-ci/bin/python
uam=target/release/uam
out=target/ci-mavlink
mkdir -p "$out"

# Start a sitl on ADDR with extra args, wait for its readiness line (printed once its socket is
# bound), run a command, stop the sitl (SIGINT: it writes its files). Ports: `free_port` (.ci/lib.sh).
with_sitl() {
    local addr=$1 dir=$2; shift 2
    local extra=()
    while [ "$1" != "--" ]; do extra+=("$1"); shift; done; shift
    rm -rf "$dir"
    "$uam" sitl scenarios/cart-42kg.toml --mavlink "$addr" --out "$dir" \
        --duration-s 300 "${extra[@]+"${extra[@]}"}" > "$dir.log" 2>&1 &
    local pid=$!
    wait_for_line "$dir.log" "uam sitl: " "$pid" || return 1
    local rc=0
    "$@" || rc=$?
    kill -INT "$pid"; wait "$pid" || rc=1
    return $rc
}

step "pymavlink drives uam sitl (UDP)"
port=$(free_port udp)
with_sitl "udpin:127.0.0.1:$port" "$out/pymavlink" -- $py scripts/mavlink_interop.py flight "$port"

step "pymavlink over TCP (uam sitl --mavlink tcpin:)"
port=$(free_port tcp)
with_sitl "tcpin:127.0.0.1:$port" "$out/pymavlink-tcp" -- $py scripts/mavlink_interop.py tcp "$port"

step "signing: good, wrong and missing key (pymavlink)"
key=$(python3 -c "import secrets; print(secrets.token_hex(32))")
echo "$key" > "$out/key.hex"
port=$(free_port udp)
with_sitl "udpin:127.0.0.1:$port" "$out/signing" --signing-key "$out/key.hex" -- $py scripts/mavlink_interop.py signing "$port" "$key"

step "MAVSDK-Python drives uam sitl"
port=$(free_port udp)
with_sitl "udpin:127.0.0.1:$port" "$out/mavsdk" -- $py scripts/mavsdk_interop.py "$port"

step "uam fly against uam sitl: cart 42 kg and door 95 cm, paper's inner loop (every must-show number enforced)"
UAM=$uam scripts/fly_sitl.sh scenarios/cart-42kg.toml dob 0 "$out/cart-dob"
$py scripts/check_fly.py "$out/cart-dob" cart
UAM=$uam scripts/fly_sitl.sh scenarios/door-95cm.toml dob 0 "$out/door-dob"
$py scripts/check_fly.py "$out/door-dob" door

step "uam fly against uam sitl with the PX4-style inner loop (reported, not required)"
UAM=$uam scripts/fly_sitl.sh scenarios/cart-42kg.toml px4 0 "$out/cart-px4" || true
$py scripts/check_fly.py "$out/cart-px4" cart --report-only
