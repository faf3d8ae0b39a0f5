from setuptools import find_packages, setup

package_name = "coop_scene"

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
    description="The 3D scene of the arms and the object (visualization_msgs/MarkerArray) for Foxglove and RViz.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": [
        "scene_node = coop_scene.node:main",
    ]},
)
