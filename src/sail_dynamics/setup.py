from setuptools import find_packages, setup

PACKAGE = "sail_dynamics"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml", "LICENSE", "README.md", "CHANGELOG.rst"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Solar sail GNC developers",
    maintainer_email="sail-dev@example.org",
    description="Simulation of the spinning solar sail: paper and 3-D models, the plant node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "plant = sail_dynamics.nodes.plant_node:main",
        ],
    },
)
