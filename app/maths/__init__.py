"""The numpy twin of every GLSL maths function, named as their GLSL files (SPEC §7)."""
