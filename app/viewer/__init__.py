"""The interactive window (glfw + Dear ImGui) over the same Renderer as `ltsd render`."""
