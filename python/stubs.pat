# nanobind stubgen patterns for _lvictl.pyi (python/CMakeLists.txt): the typed signatures of the
# two calls bound through CPython's vectorcall protocol instead of nanobind (python/src/bind_qp.cc),
# which stubgen cannot read from them; their docstrings come from the module (\doc).
# python/tests/test_qp.py checks these against the functions' own signatures.
^lvictl\._lvictl\.QpSolver\.solve$:
    def solve(self, W: numpy.ndarray, b: numpy.ndarray, J: numpy.ndarray, d: numpy.ndarray, lower: numpy.ndarray, upper: numpy.ndarray, A: numpy.ndarray | None = None, a_lower: numpy.ndarray | None = None, a_upper: numpy.ndarray | None = None) -> QpResult:
        \doc

^lvictl\._lvictl\.solve_qp$:
    def solve_qp(W: numpy.ndarray, b: numpy.ndarray, J: numpy.ndarray, d: numpy.ndarray, lower: numpy.ndarray, upper: numpy.ndarray, A: numpy.ndarray | None = None, a_lower: numpy.ndarray | None = None, a_upper: numpy.ndarray | None = None, method: str = 'active_set') -> QpResult:
        \doc
