#!/usr/bin/env python3
"""RotorPy anchor: RotorPy's quadrotor hovering for 10 s at 1 ms steps.

RotorPy has no arm, no contact and no cart: this is a bare rigid-body quadrotor (the Crazyflie
parameters of RotorPy's own examples, `rotorpy.vehicles.crazyflie_params.quad_params`), the standard
`Multirotor` (rotor dynamics, aerodynamic drag; its default integrator, scipy `solve_ivp` RK45 over
each 1 ms step) and `SE3Control`, flying to a hover point 0.2 m away (a step response, then hover).
Two loops, best of 3 repetitions each, one process:
- RotorPy's own `Environment.run` (its `simulate` loop with the default IMU and motion-capture
  models, no plots), sim_rate 1000 Hz;
- a hand loop: trajectory, controller and `vehicle.step` only.
"""

import numpy as np
from rotorpy.controllers.quadrotor_control import SE3Control
from rotorpy.environments import Environment
from rotorpy.trajectories.hover_traj import HoverTraj
from rotorpy.vehicles.crazyflie_params import quad_params
from rotorpy.vehicles.multirotor import Multirotor

import common as c

HOVER_W = np.array([0.2, 0.0, 1.0])


def initial_state():
    w_hover = np.sqrt(quad_params["mass"] * c.G_M_S2 / (4 * quad_params["k_eta"]))
    return {"x": np.array([0.0, 0.0, 1.0]), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]),
            "w": np.zeros(3), "wind": np.zeros(3), "rotor_speeds": np.full(4, w_hover)}


def run_environment():
    np.random.seed(0)  # RotorPy's sensor and motor noise use the global numpy generator
    vehicle = Multirotor(quad_params, initial_state=initial_state())
    env = Environment(vehicle, SE3Control(quad_params), HoverTraj(x0=HOVER_W), sim_rate=round(1 / c.DT_S))
    out = env.run(t_final=c.DURATION_S, terminate=False)
    return len(out["time"]) - 1, out["state"]["x"][-1]


def run_hand_loop():
    np.random.seed(0)
    vehicle, controller, traj = Multirotor(quad_params), SE3Control(quad_params), HoverTraj(x0=HOVER_W)
    state = initial_state()
    steps = round(c.DURATION_S / c.DT_S)
    for k in range(steps):
        t = k * c.DT_S
        state = vehicle.step(state, controller.update(t, state, traj.update(t)), c.DT_S)
    return steps, state["x"]


def main():
    from importlib.metadata import version

    import scipy

    print(f"# rotorpy {version('rotorpy')}, numpy {np.__version__}, scipy {scipy.__version__}; "
          f"Crazyflie {quad_params['mass']} kg quadrotor, NO arm, NO contact, NO cart")
    for name, run in (("rotorpy Environment.run", run_environment), ("rotorpy hand loop", run_hand_loop)):
        wall, (steps, x_end) = c.best_of(run)
        c.report(name, "bare quadrotor hover, SE3Control at 1 kHz, Multirotor RK45", steps, wall)
        print(f"#   end position {np.round(x_end, 4).tolist()} m (target {HOVER_W.tolist()})")


if __name__ == "__main__":
    main()
