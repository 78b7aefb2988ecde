"""Setup of the lang2ltl2_zenoh ament_python package."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "lang2ltl2_zenoh"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    include_package_data=True,
    package_data={"": ["*.yaml", "*.md", "py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="Lang2LTL-2 developers",
    maintainer_email="dev@lang2ltl2.invalid",
    description="The graph across machines over zenoh: zenoh_bridge node and ROS-free client.",
    license="MIT",
    entry_points={
        "console_scripts": [
            "zenoh_bridge_node = lang2ltl2_zenoh.nodes.zenoh_bridge_node:main",
        ],
    },
)
