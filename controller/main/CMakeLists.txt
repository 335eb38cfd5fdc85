# Owned by the controller/main module; filled in by its implementation.
