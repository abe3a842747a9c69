"""Tests of the real-servo studies (drake_ff.studies.servo)."""

from __future__ import annotations

from drake_ff.studies.servo import sampled_margins


def test_discrete_design_keeps_margin_where_emulation_loses_it(default_design):
    """Joint 1 at 1 kHz with one sample of delay (default poles, rotors only).

    Emulating the continuous design keeps about 6 degrees of phase margin
    and 0.8 dB of gain margin; the design made for the sampled, delayed plant
    keeps about 48 degrees and 10.6 dB. At 500 Hz the emulated loop is
    unstable and the discrete design is not.
    """
    rows = {
        (r["sample_rate_hz"], r["method"]): r
        for r in sampled_margins(_first(default_design), delays=(1,))
    }
    emu, disc = rows[(1000.0, "emulated")], rows[(1000.0, "discrete")]
    assert emu["stable"] and emu["phase_margin_deg"] < 10.0
    assert emu["upper_gain_margin_db"] < 2.0
    assert disc["stable"] and disc["phase_margin_deg"] > 40.0
    assert disc["upper_gain_margin_db"] > 8.0
    assert not rows[(500.0, "emulated")]["stable"]
    assert rows[(500.0, "discrete")]["stable"]


def _first(design):
    from drake_ff.design import Design

    return Design(joints=[design[0]])
