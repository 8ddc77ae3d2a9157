"""Build script of ptz_bag (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

package_name = "ptz_bag"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    package_data={"ptz_bag": ["py.typed", "params/*.yaml"]},  # PEP 561 marker, node parameter schemas
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest (setup.cfg [tool:pytest])
    zip_safe=True,
    maintainer="ptz-network developers",
    maintainer_email="ptz-network@example.com",
    description="ROS-free rosbag2 reading (streaming), writing and playback timing; record and replay nodes.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "record_node = ptz_bag.record_node:main",
            "replay_node = ptz_bag.replay_node:main",
        ],
        # the reader of bag-backed GPS units of a scenario (ptz_core.gps.read_track_bag)
        "ptz.recorded_gps": ["bag = ptz_bag.navsat:read_navsatfix_track"],
    },
)
