"""The machine a benchmark runs on, printed next to every ratio (a ratio holds for the CPU
it was measured on): the CPU model, the vector extensions luz's kernels and the peers'
choose between, and the logical CPUs. One reader of /proc/cpuinfo for every script here.
"""

import os
import platform

#: The vector extensions reported, where the CPU has them (x86-64, then Arm).
VECTOR_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512bw",
                "avx512vl", "avx512ifma", "avx512vbmi", "avx512_vnni", "neon", "asimd", "sve")


def cpu_info():
    """``{"cpu": model, "vector_extensions": [...], "cpus": n}`` from /proc/cpuinfo (the
    platform's processor name where there is no such file)."""
    model, flags = platform.processor() or platform.machine(), set()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, _, value = line.partition(":")
                key = key.strip()
                if key in ("model name", "Model") and model in ("", platform.machine()):
                    model = value.strip()
                elif key in ("flags", "Features") and not flags:
                    flags = set(value.split())
    except OSError:
        pass
    return {"cpu": model, "vector_extensions": [f for f in VECTOR_FLAGS if f in flags],
            "cpus": os.cpu_count()}
