# PX4 SITL's simulator interface (`uam sitl --px4`, docs/PX4_SITL.md) against a stand-in for PX4:
# pymavlink plays PX4's simulator_mavlink over TCP (lockstep, sensors, motor order, servos, hover).
# A free port (.ci/lib.sh `free_port`); the stand-in connects once the sitl printed "waiting for PX4".
ci_venv pymavlink
cargo build --release -p uam-cli
MAVLINK20=1 .venv-ci/bin/python scripts/px4_standin.py --uam target/release/uam --port "$(free_port tcp)"
