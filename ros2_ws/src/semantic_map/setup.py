"""Setup of the semantic_map ament_python package."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "semantic_map"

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
        (f"share/{PACKAGE}/maps/boston", glob("maps/boston/*.*")),
        (f"share/{PACKAGE}/maps/boston/images", glob("maps/boston/images/*")),
        (f"share/{PACKAGE}/docs", glob("docs/*.md")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="Lang2LTL-2 developers",
    maintainer_email="dev@lang2ltl2.invalid",
    description="GraphNav-style semantic maps and the map_server node.",
    license="MIT",
    entry_points={
        "console_scripts": [
            "map_server_node = semantic_map.nodes.map_server_node:main",
        ],
    },
)
