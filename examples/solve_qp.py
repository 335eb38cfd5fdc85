#!/usr/bin/env python3
"""Solve one QP with lvictl: min 1/2 x'Wx + b'x  s.t.  J x = d,  lower <= x <= upper."""
import numpy as np

import lvictl

W = np.diag([1.0, 2.0, 3.0])
b = np.array([-1.0, 0.0, 1.0])
J = np.array([[1.0, 1.0, 1.0]])
d = np.array([1.0])
lower, upper = np.full(3, -0.2), np.full(3, 0.8)

r = lvictl.solve_qp(W, b, J, d, lower, upper)
print(f"status={r.status} iterations={r.iterations} x={np.round(r.x, 6)} y={np.round(r.y, 6)} "
      f"|Jx - d|={abs(J @ r.x - d)[0]:.1e}")
