"""The moderngl + GLFW viewer: see a shot, act out its timing, inspect the match, save passes."""
