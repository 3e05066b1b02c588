"""What a report records of its machine: the CPU's model, family/model and vector extensions."""

from common.evaluation import environment


def test_the_cpu_entry_names_family_model_and_vector_extensions():
    zen4 = {"model name": "AMD EPYC", "cpu family": "25", "model": "17", "stepping": "1",
            "flags": "fpu sse4_2 avx avx2 fma avx512f avx512bw avx512vl avx512_vnni"}
    assert environment._cpu(zen4) == {
        "cpu": "AMD EPYC", "cpu id": "family 25 model 17 stepping 1",
        "cpu simd": "sse4_2 avx avx2 fma avx512f avx512bw avx512vl avx512_vnni"}
    zen3 = {**zen4, "model": "1", "flags": "fpu sse4_2 avx avx2 fma"}
    assert environment._cpu(zen3)["cpu simd"] == "sse4_2 avx avx2 fma"


def test_a_cpuinfo_without_family_or_flags_gives_the_model_name_alone():
    assert environment._cpu({"model name": "Neoverse"}) == {"cpu": "Neoverse"}
    assert environment._cpu({"model name": "X", "flags": "fpu"})["cpu simd"] == "none listed"
