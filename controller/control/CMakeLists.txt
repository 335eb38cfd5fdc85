# Owned by the controller/control module; filled in by its implementation.
