"""LTSD single scattering: fog lit by polygonal area lights, in one GLSL 4.3 pass.

After "Linearly Transformed Spherical Distributions for Interactive Single Scattering with
Area Lights" (Aakash KT, Ishaan Shah, P. J. Narayanan, CGF 2025). Conventions: SPEC.md §2.
"""

__version__ = "0.1.0"
