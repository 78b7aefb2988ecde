"""Setup of the apmdp_planner ament_python package."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "apmdp_planner"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    include_package_data=True,
    package_data={"": ["*.yaml", "*.json", "*.pt", "*.sha256", "*.md", "*.txt", "py.typed"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/launch", glob("launch/*.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="Lang2LTL-2 developers",
    maintainer_email="dev@lang2ltl2.invalid",
    description="AP-MDP planner and simulated base.",
    license="MIT",
    entry_points={
        "console_scripts": [
            "planner_node = apmdp_planner.nodes.planner_node:main",
            "sim_base_node = apmdp_planner.nodes.sim_base_node:main",
        ],
    },
)
