from setuptools import find_packages, setup

package_name = "coop_record"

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
    description="Recording (rosbag2-layout MCAP), replay and report of the coop suite.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": [
        "recorder = coop_record.recorder:main",
        "replay = coop_record.replay:main",
        "report = coop_record.report:main",
    ]},
)
