from setuptools import find_packages, setup

package_name = "coop_study"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="coop maintainers",
    maintainer_email="maintainers@coop-robotics.org",
    description="Studies of many transfers (capability maps) on a process pool or Ray, results in Parquet.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": [
        "study = coop_study.__main__:main",
    ]},
)
