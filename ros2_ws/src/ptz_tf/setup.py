"""Build script of ptz_tf (ament_python)."""

from glob import glob

from setuptools import find_packages, setup

package_name = "ptz_tf"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    package_data={"ptz_tf": ["py.typed", "params/*.yaml"]},  # PEP 561 marker, node parameter schema
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest (setup.cfg [tool:pytest])
    zip_safe=True,
    maintainer="ptz-network developers",
    maintainer_email="ptz-network@example.com",
    description="TF of the camera network: map -> <cam>_mount (static), <cam>_mount -> <cam>_head -> "
                "<cam>_optical.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "camera_tf_node = ptz_tf.camera_tf_node:main",
        ],
    },
)
