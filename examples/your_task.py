#!/usr/bin/env python3
"""Build a task in code and run it: the Panda's hand draws a 15 cm line in 3 s with the MVN scheme,
then holds for 0.5 s; prints the summary's key figures and the worst joint speed."""
import numpy as np

import lvictl

sc = lvictl.Scenario.from_toml("""
name = "your_task"
urdf = "models/panda/panda.urdf"
q0 = [0.0, -0.4, 0.0, -2.2, 0.0, 1.8, 0.8]
duration = 1.0
rate_hz = 1000.0
scheme = "mvn"
[task]
frame = "panda_hand"
[line]
start = "fk"
delta = [0.0, 0.0, 0.0]
[gains]
velocity_task_kp = 20.0
""")
sc.line_delta = np.array([0.15, 0.05, -0.05])   # every field can be set from Python
sc.duration, sc.hold, sc.scheme = 3.0, 0.5, "mvn"

run = lvictl.simulate(sc)
s = run.summary
qd = run.joint_matrix("qd", "rad_s")
print(f"{sc.name}: scheme={s['scheme']} completed={run.completed} ticks={len(run.ticks['t_s'])} "
      f"ee_error_max={s['ee_error_max_m']:.2e} m worst |qd|={np.abs(qd).max():.3f} rad/s "
      f"solve p99 (from the ticks) {np.percentile(run.ticks['solve_us'], 99):.1f} us")
