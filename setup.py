"""The package layout for setuptools; the metadata is in pyproject.toml.

The shipped data stay at the top of the checkout (scenes/, aircraft/,
models/: the README's paths such as scenes/campaigns/quick.toml work there)
and install inside the package (harness/scenes, harness/aircraft,
harness/models), where harness/paths.py finds them from any folder.
pyproject.toml alone cannot say this: its ``packages`` is either a ``find``
(which sees only harness/) or a fixed list (which a new subpackage would
silently miss), so the code packages are found here and the data packages
added with their folders. Every folder is listed as a package (namespace
ones included), so setuptools warns of none it would leave out.
"""

from setuptools import find_namespace_packages, setup

#: Data package -> the checkout folder it is built from (package-data in pyproject.toml).
SHIPPED = {"harness.scenes": "scenes", "harness.aircraft": "aircraft", "harness.models": "models"}


def shipped_packages() -> list[str]:
    """Each data package and its sub-folders (scenes/campaigns -> harness.scenes.campaigns), so setuptools
    treats none of them as an unlisted package."""
    out = []
    for package, folder in SHIPPED.items():
        subs = find_namespace_packages(where=folder, exclude=["*__pycache__"])
        out += [package] + [f"{package}.{sub}" for sub in subs]
    return out


setup(
    # namespace: harness/camera/shaders and the vendored pyrender's shaders/ are data folders too
    packages=find_namespace_packages(include=["harness", "harness.*"], exclude=["*.__pycache__"]) + shipped_packages(),
    package_dir=SHIPPED,
)
