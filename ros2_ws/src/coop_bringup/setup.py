from glob import glob

from setuptools import find_packages, setup

package_name = "coop_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="coop maintainers",
    maintainer_email="maintainers@coop-robotics.org",
    description="Launch file, the demo pipeline and `make up` for the coop suite.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": [
        "demo = coop_bringup.demo:main",
        "up = coop_bringup.up:main",
    ]},
)
