from setuptools import find_packages, setup

PACKAGE = "sail_ros_common"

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
    description="ROS glue shared by every sail node.",
    license="Apache-2.0",
)
