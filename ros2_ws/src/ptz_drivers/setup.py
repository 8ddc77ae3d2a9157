"""Build script of ptz_drivers (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

package_name = "ptz_drivers"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    package_data={"ptz_drivers": ["py.typed", "params/*.yaml"]},  # PEP 561 marker, node parameter schemas
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest (setup.cfg [tool:pytest])
    zip_safe=True,
    maintainer="ptz-network developers",
    maintainer_email="ptz-network@example.com",
    description="Real PTZ camera drivers: generic driver core, ONVIF back-end, PTZ calibration.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "device_driver_node = ptz_drivers.driver_node:main",
            "fake_onvif = ptz_drivers.fake_onvif:main",
            "ptz_calibrate = ptz_drivers.calibration_tool:main",
            "detection_adapter_node = ptz_drivers.detection_adapter_node:main",
            "detector_node = ptz_drivers.detector_node:main",
        ],
    },
)
