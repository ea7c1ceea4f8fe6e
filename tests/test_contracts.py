"""The master's contracts (orchestrator.core.backend) hold for both backends, and its exchange plan
is made of named parts."""

import pytest

from conftest import SCENARIOS
from orchestrator.core import runner
from orchestrator.core.backend import Backend, ComponentInstance
from orchestrator.core.exchange import ExchangePlan, FinalRead, Read, Stage, Write, exchange_plan
from orchestrator.core.master import prepare


@pytest.mark.parametrize("name", ["fmu", "in-process"])
def test_both_backends_and_their_instances_keep_the_contract(fmu_dir, name):
    system = runner.load(SCENARIOS / "step_response.yaml", build=False)
    backend = runner.backend(name)
    assert isinstance(backend, Backend) and backend.name == name
    prepared = prepare(system, backend)
    try:
        assert set(prepared.instances) == set(system.instances)
        for instance_name, instance in prepared.instances.items():
            assert isinstance(instance, ComponentInstance) and instance.name == instance_name
        plan = exchange_plan(system, prepared.instances)
        assert isinstance(plan, ExchangePlan) and plan.columns[0] == "time" and len(plan.units) == len(plan.columns)
        assert all(isinstance(stage, Stage) for stage in plan.stages)
        assert all(isinstance(read, Read) for stage in plan.stages for read in stage.reads)
        assert all(isinstance(write, Write) for stage in plan.stages for write in stage.writes)
        assert all(isinstance(read, FinalRead) for read in plan.final_reads)
        # every recorded column but time is filled by exactly one stage or final read
        filled = [c for stage in plan.stages for c, _, _ in stage.recorded] + \
                 [c for read in plan.final_reads for c, _ in read.recorded]
        assert sorted(filled) == list(range(1, len(plan.columns)))
    finally:
        prepared.close()
