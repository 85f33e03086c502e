import os

# headless MuJoCo rendering for every test that renders
os.environ.setdefault("MUJOCO_GL", "egl")
