"""ContinuousController asks a law with memory once per integrator stage: its output port
and its derivatives, evaluated on the same context, share one evaluation, and give the
law's own numbers bit for bit; other inputs evaluate the law again."""

from dataclasses import replace

import numpy as np
from helpers.factories import preset

from design.settings import settings_for
from models.controllers import CONTROLLERS, ContinuousController, build_controller_model
from models.drives import TorqueEnvelope


def _counted_mrac():
    design = preset("trallfa")
    settings = settings_for("mrac", rate_Hz=None)
    model = build_controller_model(design, settings, q_nominal=np.array([0.0, 0.3, 0.8]))
    spec = CONTROLLERS["mrac"](model, settings)
    calls = []

    def law(*args):
        calls.append(args[0])
        return spec.law(*args)

    return model, spec, replace(spec, law=law), calls


def _stage(controller, context):
    """The output, then the derivatives, as an integrator stage asks for them."""
    u = controller.get_output_port(0).Eval(context)
    derivatives = controller.AllocateTimeDerivatives()
    controller.CalcTimeDerivatives(context, derivatives)
    return u, derivatives.CopyToVector()


def test_output_and_derivatives_share_one_law_evaluation():
    model, spec, counted, calls = _counted_mrac()
    controller = ContinuousController(model, counted)
    context = controller.CreateDefaultContext()
    x = np.array([0.1, 0.35, 0.75, 0.2, -0.1, 0.3])
    ref = np.array([0.12, 0.3, 0.8, 0.25, -0.05, 0.2, 1.0, -2.0, 0.5])
    state_port = controller.get_input_port(0).FixValue(context, x)
    controller.get_input_port(1).FixValue(context, ref)
    envelope = TorqueEnvelope.of(model.design)
    for k, t in enumerate((0.25, 0.2500001)):
        context.SetTime(t)
        x = x + 0.01 * k
        state_port.GetMutableData().get_mutable_value().SetFromVector(x)
        u, rates = _stage(controller, context)
        assert len(calls) == k + 1  # once per stage, again for new inputs
        u_law, rates_law = spec.law(t, x[:3], x[3:], ref[:3], ref[3:6], ref[6:], spec.memory0)
        assert np.array_equal(u, envelope.saturate(u_law, x[3:]))
        assert np.array_equal(rates, rates_law)
