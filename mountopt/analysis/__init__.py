"""Numerical analysis of a design with numpy/scipy: modes, energy, forces, static deflection."""
