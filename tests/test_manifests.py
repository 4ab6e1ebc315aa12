"""Build manifests of the generated headers, and the guard against -ffast-math.

A firmware project consumes ``generated/<name>/`` through CMake
(``add_subdirectory`` and the INTERFACE target ``<name>_observer``) or
PlatformIO (``library.json``); both are built here for the host and, with
CMake, for a Cortex-M4F with arm-none-eabi-gcc.
"""

import json
import subprocess

import pytest

from harness import GENERATED, SHIPPED, compiler, run, tool

CONSUMER = """
cmake_minimum_required(VERSION 3.13)
project(consumer C)
add_subdirectory({generated} generated)
{target}
target_link_libraries(app PRIVATE {name}_observer)
"""

MAIN = """
#include <stdio.h>
#include "{name}_observer.h"
#include "{name}_observer_q.h"
int main(void)
{{
    {name}_kf_t kf;
    {name}_kfq_t kfq;
    {name}_kf_init(&kf);
    {name}_kfq_init(&kfq);
    printf("%g %ld\\n", (double){name}_kf_step(&kf{zeros}), (long){name}_kfq_step(&kfq{izeros}));
    return 0;
}}
"""


def _module(name):
    import importlib.util
    spec = importlib.util.spec_from_file_location(f"m_{name}", GENERATED / name /
                                                  f"{name}_observer.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _consumer(tmp_path, name, target):
    module = _module(name)
    n = len(module.INPUTS) + len(module.MEASURED)
    (tmp_path / "main.c").write_text(MAIN.format(name=name, zeros=", 0.0" * n,
                                                 izeros=", 0" * n))
    (tmp_path / "CMakeLists.txt").write_text(CONSUMER.format(
        generated=(GENERATED / name).as_posix(), target=target, name=name))
    return tmp_path


@pytest.mark.parametrize("name", SHIPPED)
def test_the_manifests_name_the_headers_and_the_target(name):
    manifest = json.loads((GENERATED / name / "library.json").read_text())
    headers = sorted(p.name for p in (GENERATED / name).glob("*.h"))
    assert manifest["headers"] == headers and manifest["name"] == f"{name}_observer"
    assert manifest["build"]["includeDir"] == "."
    cmake = (GENERATED / name / "CMakeLists.txt").read_text()
    assert f"add_library({name}_observer INTERFACE)" in cmake
    assert cmake.startswith("# CMakeLists.txt: generated from templates/CMakeLists.txt.j2")


@pytest.mark.slow
@pytest.mark.parametrize("header", ["observer", "control"])
@pytest.mark.parametrize("flag", ["-ffast-math", "-ffinite-math-only"])
def test_the_float_headers_refuse_fast_math(tmp_path, header, flag):
    source = tmp_path / "probe.c"
    source.write_text(f'#include "rfsea_{header}.h"\n')
    proc = subprocess.run([compiler(), flag, "-I", GENERATED / "rfsea", "-c", source, "-o",
                           tmp_path / "probe.o"], capture_output=True, text=True)
    assert proc.returncode != 0 and "-ffast-math" in proc.stderr
    run([compiler(), "-std=c99", "-I", GENERATED / "rfsea", "-c", source, "-o",
         tmp_path / "probe.o"])


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_a_cmake_consumer_builds_and_runs_on_the_host(tmp_path, name):
    cmake = tool("cmake")
    (tmp_path / "src").mkdir()
    src = _consumer(tmp_path / "src", name, "add_executable(app main.c)")
    build = tmp_path / "build"
    run([cmake, "-S", src, "-B", build, f"-DCMAKE_C_COMPILER={compiler()}",
         "-DCMAKE_C_FLAGS=-Wall -Wextra -Werror"])
    run([cmake, "--build", build])
    out = run([build / "app"]).stdout.split()
    assert [float(v) for v in out] == [0.0, 0.0]


@pytest.mark.slow
def test_a_cmake_consumer_builds_for_a_cortex_m4f(tmp_path):
    cmake, gcc = tool("cmake"), tool("arm-none-eabi-gcc")
    (tmp_path / "src").mkdir()
    src = _consumer(tmp_path / "src", "rfsea", "add_library(app STATIC main.c)")
    (src / "main.c").write_text('#define RFSEA_REAL float\n#include "rfsea_observer.h"\n'
                                '#include "rfsea_observer_q.h"\n#include "rfsea_control.h"\n'
                                'float fw_step(rfsea_kf_t *kf, float u, float a, float b)\n'
                                '{ return rfsea_kf_step(kf, u, a, b); }\n')
    build = tmp_path / "build"
    run([cmake, "-S", src, "-B", build, "-DCMAKE_SYSTEM_NAME=Generic",
         f"-DCMAKE_C_COMPILER={gcc}", "-DCMAKE_TRY_COMPILE_TARGET_TYPE=STATIC_LIBRARY",
         "-DCMAKE_C_FLAGS=-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -Os "
         "-Wall -Wextra -Werror -Wdouble-promotion"])
    run([cmake, "--build", build])
    assert any(build.rglob("libapp.a"))
