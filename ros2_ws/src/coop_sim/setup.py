from setuptools import find_packages, setup

package_name = "coop_sim"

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
    description="MuJoCo simulation of the two arms and the object, driven like joint_trajectory_controllers.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": [
        "sim_node = coop_sim.node:main",
        "write_mjcf = coop_sim.write:main",
    ]},
)
