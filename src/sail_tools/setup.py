from setuptools import find_packages, setup

PACKAGE = "sail_tools"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["report_assets/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml", "LICENSE", "README.md", "CHANGELOG.rst"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="Solar sail GNC developers",
    maintainer_email="sail-dev@example.org",
    description="Recorder, replay, plots, paper tables, trade-off, model comparison, benchmarks.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "recorder = sail_tools.recorder:main",
            "markers = sail_tools.nodes.markers_node:main",
            "replay = sail_tools.replay:main",
            "paper = sail_tools.paper_cli:main",
            "trade = sail_tools.trade:main",
            "compare_models = sail_tools.compare_models:main",
            "parameter_table = sail_tools.parameter_table:main",
        ],
    },
)
