"""The tower-type library: parametric lattice models scaled by height."""
