"""One compiled call for several kernel calls does what the calls do one by one."""

from __future__ import annotations

import numpy as np
import pytest
from kernels_for_tests import add_scaled, record_noise

from controllers.kernel_call import KernelCall, clear, fuse, repeated
from telecoop_envs.core.step_noise import StepNoise, next_noise_row


def test_fused_calls_equal_the_calls_in_order_and_share_arrays() -> None:
    a, b, out = np.arange(4.0), np.full(4, 2.0), np.ones(4)
    calls = [KernelCall(clear, (out,)), KernelCall(add_scaled, (out, a, 3.0)), KernelCall(add_scaled, (out, b, -1.0))]
    fused = fuse(calls)
    assert len(fused.arguments) == 5  # out, a, 3.0, b, -1.0: the shared array once
    fused()
    expected = 3.0 * a - b
    np.testing.assert_array_equal(out, expected)
    fused()  # each run starts from the arrays as they are: the clear runs first again
    np.testing.assert_array_equal(out, expected)


def test_a_repeated_call_runs_the_call_that_many_times_in_place() -> None:
    out, values = np.zeros(3), np.array([1.0, 2.0, 3.0])
    call = KernelCall(add_scaled, (out, values, 0.5))
    repeated(call)(4)
    np.testing.assert_array_equal(out, 2.0 * values)
    repeated(call)(0)
    np.testing.assert_array_equal(out, 2.0 * values)


def test_step_noise_gives_each_tick_its_row_and_keeps_its_array() -> None:
    noise, seen = StepNoise(2), np.zeros((3, 2))
    noise.draw(3, np.random.default_rng(0))
    table = noise.table
    call = KernelCall(record_noise, (noise.table, noise.tick, seen))
    for _ in range(3):
        call()
    np.testing.assert_array_equal(seen, np.random.default_rng(0).standard_normal((3, 2)))
    noise.draw(3, np.random.default_rng(1))
    assert noise.table is table and noise.tick[0] == 0  # the fused call's argument stays valid
    assert next_noise_row(noise.table, noise.tick).shape == (2,)


def test_fuse_refuses_a_python_function() -> None:
    with pytest.raises(TypeError, match="compiled kernels"):
        fuse([KernelCall(lambda x: None, (np.zeros(1),))])
