"""OpenGL: context, shader composition, the compute harness and the Renderer."""
