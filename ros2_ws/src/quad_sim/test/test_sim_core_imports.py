"""quad_sim's core imports and runs with no ROS module (quad_sim comes from the workspace overlay)."""
import subprocess
import sys

BLOCKED = ["rclpy", "rclpy.node", "rcl_interfaces", "ament_index_python", "quad_msgs",
           "geometry_msgs", "nav_msgs", "std_msgs", "rosgraph_msgs"]


def test_core_modules_import_without_ros():
    import quad_sim
    assert {"state", "vehicle", "dynamics", "disturbance"} <= set(quad_sim.CORE_MODULES)
    code = (
        "import sys\n"
        + "".join(f"sys.modules[{name!r}] = None\n" for name in BLOCKED)
        + "import importlib, quad_sim\n"
        + "for name in quad_sim.CORE_MODULES:\n"
        + "    importlib.import_module('quad_sim.' + name)\n"
        + "ros = sorted(m for m in sys.modules if m.split('.')[0] in {'rclpy', 'rcl_interfaces'} and sys.modules[m])\n"
        + "assert not ros, ros\n"
        + "from quad_sim import Simulator, WrenchCommand, load_vehicle\n"
        + "Simulator(load_vehicle()).step(WrenchCommand(0.0), 0.004)\n"
        + "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_blocking_works():
    # Guards the test above: a module that needs rclpy must fail under the same blocking.
    code = "import sys\nsys.modules['rclpy'] = None\nimport rclpy\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode != 0 and "rclpy" in out.stderr
