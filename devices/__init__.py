"""Input sources that turn a mouse, a pen tablet or a serial digitizer into time-stamped pen samples.

No USD here: devices depend only on ``usdretime.sketch`` (pxr-free), numpy, pyserial and glfw.
"""
