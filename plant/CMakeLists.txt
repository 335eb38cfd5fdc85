# Owned by the plant module; filled in by its implementation.
