"""Builds a Python package for signloc_msgs (Sign, SignElement) against the ROS 2 Kilted
wheels in a venv, so that rclpy can decode what signnav publishes on /signnav/sign.

Without colcon or CMake: rosidl's own generators (C structs, C type support, Fast DDS and introspection C
type support, Python) run from Python, and gcc/g++ compile their output into the
libraries and extension modules rclpy loads. Usage:

    python build_signloc_msgs.py VENV OUT

OUT gets lib/*.so and signloc_msgs/ (the Python package); put OUT on PYTHONPATH and
OUT/lib on LD_LIBRARY_PATH.
"""

import importlib
import os
import pathlib
import shutil
import subprocess
import sys
import sysconfig

HERE = pathlib.Path(__file__).resolve().parent
PACKAGE = "signloc_msgs"
MESSAGES = ["SignElement", "Sign"]


def run(cmd):
    subprocess.run(cmd, check=True)


def main():
    venv = pathlib.Path(sys.argv[1]).resolve()
    out = pathlib.Path(sys.argv[2]).resolve()
    os.environ["AMENT_PREFIX_PATH"] = str(venv)
    work = out / "work"
    shutil.rmtree(out, ignore_errors=True)
    (work / "src" / PACKAGE / "msg").mkdir(parents=True)
    for name in MESSAGES:
        shutil.copy(HERE / PACKAGE / "msg" / f"{name}.msg", work / "src" / PACKAGE / "msg")

    from rosidl_cli.command.hash.api import generate_type_hashes
    from rosidl_cli.command.translate.api import translate

    idl = translate(
        package_name=PACKAGE,
        interface_files=[f"{work / 'src' / PACKAGE}:msg/{n}.msg" for n in MESSAGES],
        include_paths=[str(venv / "share")],
        output_format="idl",
        output_path=work / "idl",
    )
    hashes = generate_type_hashes(
        package_name=PACKAGE,
        interface_files=idl,
        include_paths=[str(venv / "share")],
        output_path=work / "hash",
    )
    gen = work / "gen"
    generators = [
        ("rosidl_generator_c.cli", "GenerateC", gen / "c", True),
        ("rosidl_typesupport_c.cli", "GenerateCTypesupport", gen / "ts_c", False),
        ("rosidl_typesupport_fastrtps_c.cli", "GenerateFastRTPSCTypesupport", gen / "fastrtps_c", False),
        ("rosidl_typesupport_introspection_c.cli", "GenerateIntrospectionCTypesupport",
         gen / "introspection_c", False),
        ("rosidl_generator_py.cli", "GeneratePython", gen / "py", False),
    ]
    for module, cls, target, wants_hashes in generators:
        generator = getattr(importlib.import_module(module), cls)(cls)
        args = [PACKAGE, idl, [str(venv / "share")], target]
        if wants_hashes:
            args.append(hashes)
        generator.generate(*args)

    # Headers as <signloc_msgs/msg/...>, next to the dependencies' include/<pkg>/<pkg>.
    include = work / "include"
    for part in ["c", "fastrtps_c", "introspection_c"]:
        shutil.copytree(gen / part, include / PACKAGE, dirs_exist_ok=True)
    includes = [f"-I{include}", f"-I{venv / 'include'}"]
    includes += [f"-I{p}" for p in sorted((venv / "include").iterdir())]
    py_include = sysconfig.get_paths()["include"]
    import numpy

    includes += [f"-I{py_include}", f"-I{numpy.get_include()}"]
    lib = out / "lib"
    lib.mkdir(parents=True)
    link = [f"-L{venv / 'lib'}", f"-L{lib}", f"-Wl,-rpath,{venv / 'lib'}", f"-Wl,-rpath,{lib}"]

    def shared(name, sources, compiler, libs):
        run([compiler, "-shared", "-fPIC", "-O1", "-o", str(name), *map(str, sources),
             *includes, *link, *[f"-l{l}" for l in libs]])

    c = sorted((gen / "c" / "msg" / "detail").glob("*.c"))
    shared(lib / f"lib{PACKAGE}__rosidl_generator_c.so", c, "gcc",
           ["rosidl_runtime_c", "rcutils", "std_msgs__rosidl_generator_c",
            "builtin_interfaces__rosidl_generator_c"])
    fast = sorted((gen / "fastrtps_c").rglob("*.cpp"))
    shared(lib / f"lib{PACKAGE}__rosidl_typesupport_fastrtps_c.so", fast, "g++",
           [f"{PACKAGE}__rosidl_generator_c", "rosidl_runtime_c", "rosidl_typesupport_fastrtps_c",
            "rosidl_typesupport_fastrtps_cpp", "fastcdr", "rcutils", "rmw",
            "std_msgs__rosidl_typesupport_fastrtps_c",
            "builtin_interfaces__rosidl_typesupport_fastrtps_c",
            "std_msgs__rosidl_generator_c", "builtin_interfaces__rosidl_generator_c"])
    intro = sorted((gen / "introspection_c").rglob("*.c"))
    shared(lib / f"lib{PACKAGE}__rosidl_typesupport_introspection_c.so", intro, "gcc",
           [f"{PACKAGE}__rosidl_generator_c", "rosidl_runtime_c", "rcutils",
            "std_msgs__rosidl_typesupport_introspection_c",
            "builtin_interfaces__rosidl_typesupport_introspection_c",
            "std_msgs__rosidl_generator_c", "builtin_interfaces__rosidl_generator_c"])
    ts = sorted((gen / "ts_c").rglob("*.cpp"))
    shared(lib / f"lib{PACKAGE}__rosidl_typesupport_c.so", ts, "g++",
           [f"{PACKAGE}__rosidl_generator_c", "rosidl_typesupport_c", "rosidl_runtime_c",
            "rcutils", "rcpputils"])
    py_c = sorted((gen / "py" / "msg").glob("*_s.c"))
    shared(lib / f"lib{PACKAGE}__rosidl_generator_py.so", py_c, "gcc",
           [f"{PACKAGE}__rosidl_generator_c", "rosidl_runtime_c", "rcutils",
            "std_msgs__rosidl_generator_py", "std_msgs__rosidl_generator_c",
            "builtin_interfaces__rosidl_generator_py", "builtin_interfaces__rosidl_generator_c"])
    package = out / PACKAGE
    shutil.copytree(gen / "py", package, ignore=shutil.ignore_patterns("*.c"))
    (package / "__init__.py").touch()
    shared(package / f"{PACKAGE}_s__rosidl_typesupport_c.so",
           [gen / "py" / f"_{PACKAGE}_s.ep.rosidl_typesupport_c.c"], "gcc",
           [f"{PACKAGE}__rosidl_generator_py", f"{PACKAGE}__rosidl_typesupport_c",
            f"{PACKAGE}__rosidl_generator_c", "rosidl_runtime_c", "rcutils"])
    shutil.rmtree(work)
    print(f"built {PACKAGE} in {out}")


if __name__ == "__main__":
    main()
