"""Setup of the lang2ltl2_grounding ament_python package."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "lang2ltl2_grounding"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    include_package_data=True,
    package_data={"": ["*.yaml", "*.json", "*.jsonl", "*.csv", "*.pt", "*.sha256", "*.md", "*.txt",
                      "py.typed"]},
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
    description="Lang2LTL-2 grounding cores, their nodes, and the ground and translate commands.",
    license="MIT",
    entry_points={
        "console_scripts": [
            "srer_node = lang2ltl2_grounding.nodes.srer_node:main",
            "lt_node = lang2ltl2_grounding.nodes.lt_node:main",
            "reg_node = lang2ltl2_grounding.nodes.reg_node:main",
            "spg_node = lang2ltl2_grounding.nodes.spg_node:main",
            "grounding_node = lang2ltl2_grounding.nodes.grounding_node:main",
        ],
        # `lang2ltl2 map caption --captioners remote` finds the vision captioner here.
        "semantic_map.captioners": [
            "remote = lang2ltl2_grounding.core.captioning:RemoteCaptioner",
        ],
    },
)
