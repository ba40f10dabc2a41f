from setuptools import find_packages, setup

PACKAGE = "sail_controller"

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
    description="Flight software of the solar sail: the controller and the power monitor.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "controller = sail_controller.nodes.controller_node:main",
            "power_monitor = sail_controller.nodes.power_monitor_node:main",
        ],
    },
)
