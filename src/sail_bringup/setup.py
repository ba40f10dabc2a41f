from glob import glob

from setuptools import find_packages, setup

PACKAGE = "sail_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml", "LICENSE", "README.md", "CHANGELOG.rst"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml") + glob("config/*.xml")),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.yaml")),
        (f"share/{PACKAGE}/scenarios", glob("scenarios/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Solar sail GNC developers",
    maintainer_email="sail-dev@example.org",
    description="The sail's node graph: graph and parameter files, scenarios, launcher, runner.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "launch = sail_bringup.launch:main",
            "run_scenario = sail_bringup.run_scenario:main",
            "bench = sail_bringup.bench:main",
            "montecarlo = sail_bringup.montecarlo_cli:main",
            "profile = sail_bringup.graph_profile:main",
        ],
    },
)
