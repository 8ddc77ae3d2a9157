"""Build script of ptz_sim (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

package_name = "ptz_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    package_data={"ptz_sim": ["py.typed", "params/*.yaml"]},  # PEP 561 marker, node parameter schemas
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest (setup.cfg [tool:pytest])
    zip_safe=True,
    maintainer="ptz-network developers",
    maintainer_email="ptz-network@example.com",
    description="Simulated world and simulated PTZ camera drivers.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "world_node = ptz_sim.world_node:main",
            "camera_driver_node = ptz_sim.camera_driver_node:main",
            "scenario_tool = ptz_sim.scenario_tool:main",
        ],
    },
)
