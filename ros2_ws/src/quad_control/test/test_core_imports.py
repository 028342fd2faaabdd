"""Every core module imports with rclpy unavailable (pure core, thin node); the packages come
from the workspace overlay."""
import subprocess
import sys


CORE_MODULES = ["quad_control", "quad_control.base", "quad_control.pid", "quad_control.lqr",
                "quad_control.ladrc", "quad_control.registry", "quad_control.references",
                "quad_control.closed_loop", "quad_control.scenario"]


def test_core_modules_import_without_rclpy():
    code = (
        "import sys\n"
        "for name in ('rclpy', 'rclpy.node', 'rcl_interfaces', 'std_msgs', 'geometry_msgs',"
        " 'nav_msgs', 'quad_msgs'):\n"
        "    sys.modules[name] = None  # makes 'import name' raise ImportError\n"
        "import importlib\n"
        f"for m in {CORE_MODULES!r}:\n"
        "    importlib.import_module(m)\n"
        "loaded = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rcl_interfaces')"
        " and sys.modules[m] is not None]\n"
        "assert not loaded, loaded\n"
        "print('ok')\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("ok")
