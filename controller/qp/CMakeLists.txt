# Owned by the controller/qp module; filled in by its implementation.
