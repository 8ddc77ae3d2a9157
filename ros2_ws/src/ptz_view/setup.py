"""Build script of ptz_view (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

package_name = "ptz_view"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/layouts", glob("layouts/*.json")),
    ],
    package_data={"ptz_view": ["py.typed", "params/*.yaml"]},  # PEP 561 marker, node parameter schema
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest (setup.cfg [tool:pytest])
    zip_safe=True,
    maintainer="ptz-network developers",
    maintainer_email="ptz-network@example.com",
    description="Foxglove view of the network: a WebSocket server for a running graph and an MCAP export of "
    "any bag, over one ROS-free conversion.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "view_node = ptz_view.view_node:main",
            "ptz_view_export = ptz_view.export:main",
        ],
    },
)
