"""The radio between the robots (formation_lib.communication): the paper's instant, lossless
sharing by default; a channel with delay, independent or bursty losses and a message size."""

import numpy as np
import pytest

from formation_lib import scenarios, simulate
from formation_lib.communication import Messenger, gilbert_elliott, new_inbox, send
from formation_lib.parameters import CommunicationParams

SHORT = 10.0  # [s] long enough for both robots to see the leader and detect it


def _run(mode, channel=None, **changes):
    sc = scenarios.paper(mode, duration=changes.pop("duration", SHORT), **changes)
    if channel is not None:
        sc = sc.replace(communication=channel)
    return simulate(sc, warn=False)


def test_a_lossless_channel_without_delay_is_the_paper_s_sharing_bit_for_bit():
    # each robot then keeps its own store, filled in the same order as the group's one store
    ideal, channel = _run("cooperative"), _run("cooperative", CommunicationParams("bernoulli"))
    for name in ("pose", "estimate", "n_points", "v", "omega"):
        np.testing.assert_array_equal(getattr(channel, name), getattr(ideal, name), err_msg=name)
    np.testing.assert_array_equal(channel.received, ideal.received)
    assert ideal.received.sum() > 1000 and not channel.lost.any()


def test_a_channel_that_loses_everything_is_the_separate_mode_bit_for_bit():
    # with one initial guess for both (the mean of equal guesses is that guess), a robot that
    # receives nothing detects from its own points, as in separate mode
    guess = ((0.02, -0.01), (0.02, -0.01))
    alone = _run("separate", initial_guess=guess)
    deaf = _run("cooperative", CommunicationParams("bernoulli", loss=1.0), initial_guess=guess)
    for name in ("pose", "estimate", "n_points"):
        np.testing.assert_array_equal(getattr(deaf, name), getattr(alone, name), err_msg=name)
    assert not deaf.received.any() and deaf.lost.sum() == deaf.sent.sum()


def test_the_separate_mode_shares_nothing_whatever_the_channel():
    alone = _run("separate")
    noisy = _run("separate", CommunicationParams("gilbert_elliott", delay=5, loss=0.3))
    np.testing.assert_array_equal(noisy.pose, alone.pose)
    assert not noisy.sent.any() and not noisy.received.any()


@pytest.mark.parametrize("delay", [1, 7, 40])
def test_a_delayed_message_arrives_delay_samples_after_it_was_sent(delay):
    # what a robot receives at k is what its partner sent at k - delay, and the newest partner
    # point it holds is then delay samples old
    r = _run("cooperative", CommunicationParams("bernoulli", delay=delay))
    sent, received = r.sent, r.received
    np.testing.assert_array_equal(received[delay:, 0], sent[:-delay, 1])
    np.testing.assert_array_equal(received[delay:, 1], sent[:-delay, 0])
    assert not received[:delay].any()
    flowing = received > 0
    np.testing.assert_array_equal(r.age[flowing], np.full(flowing.sum(), delay))


def test_a_longer_delay_costs_formation_error():
    # the points of a delayed message lie where the leader was: the estimate lags behind
    err = [
        np.median(_run("cooperative", CommunicationParams("bernoulli", delay=d), duration=20.0).d_S[-500:])
        for d in (0, 50)
    ]
    assert err[1] > err[0] + 0.005, err


def test_independent_losses_lose_their_share_of_the_points():
    p = 0.3
    r = _run("cooperative", CommunicationParams("bernoulli", loss=p), duration=30.0)
    lost, got = r.lost.sum(), r.received.sum()
    share = lost / (lost + got)
    n = lost + got
    assert abs(share - p) < 4 * np.sqrt(p * (1 - p) / n) + 0.01, share  # a message is 1-6 points


def test_the_gilbert_elliott_channel_loses_in_bursts_of_its_mean_length():
    # Gilbert's channel (nothing lost when good, everything when bad): the share of messages
    # lost is the bad state's stationary share, to_bad / (to_bad + to_good), and a run of
    # losses lasts 1 / to_good samples on average; against independent losses of that share,
    # whose runs last 1 / (1 - share)
    params = CommunicationParams("gilbert_elliott", loss=0.0, loss_bad=1.0, to_bad=0.02, to_good=0.2)
    ok = gilbert_elliott(np.random.default_rng(5), 200_000, (1,), params)[:, 0]
    lost = ~ok
    assert lost.mean() == pytest.approx(0.02 / 0.22, abs=0.01)
    edges = np.flatnonzero(np.diff(np.r_[0, lost.astype(int), 0]))
    runs = edges[1::2] - edges[::2]
    assert runs.mean() == pytest.approx(1 / 0.2, rel=0.1)
    assert runs.mean() > 3 * 1 / (1 - lost.mean())


def test_a_message_carries_the_nearest_points_up_to_its_capacity():
    # robot 0 reads five points; a message of 2 carries its two shortest ranges, in beam order
    ranges = np.array([[0.2, np.nan, 0.05, 0.3, 0.01, 0.05], [np.nan] * 6])
    points = np.arange(24, dtype=float).reshape(2, 6, 2)
    labels = np.zeros((2, 6), dtype=np.int64)
    delivered = np.ones((1, 2, 2), dtype=bool)
    for capacity, beams in ((2, [2, 4]), (3, [2, 4, 5]), (6, [0, 2, 3, 4, 5])):
        messenger = Messenger(True, 0, capacity, delivered)
        inbox = new_inbox(messenger, 2, 6)
        send(0, (ranges, points, labels), messenger, inbox)
        n = inbox.n[0, 1, 0]
        assert n == len(beams) and inbox.heard[0, 0] == len(beams)
        np.testing.assert_array_equal(inbox.x[0, 1, 0, :n], points[0, beams, 0])


def test_a_message_size_caps_what_is_sent():
    r = _run("cooperative", CommunicationParams("bernoulli", capacity=1))
    assert r.sent.max() == 1 and r.received.max() == 1 and r.sent.sum() > 500


@pytest.mark.parametrize(
    "changes, name",
    [
        ({"channel": "bernoulli", "delay": -1}, "delay"),
        ({"channel": "bernoulli", "delay": 1.5}, "delay"),
        ({"channel": "bernoulli", "delay": True}, "delay"),
        ({"channel": "bernoulli", "loss": 1.5}, "loss"),
        ({"channel": "bernoulli", "loss": float("nan")}, "loss"),
        ({"channel": "gilbert_elliott", "to_bad": -0.1}, "to_bad"),
        ({"channel": "gilbert_elliott", "loss_bad": 2.0}, "loss_bad"),
        ({"channel": "bernoulli", "capacity": 0}, "capacity"),
        ({"channel": "radio"}, "channel"),
        ({"channel": "ideal", "delay": 3}, "ideal"),
    ],
)
def test_bad_communication_is_a_one_line_value_error(changes, name):
    with pytest.raises(ValueError) as err:
        CommunicationParams(**changes)
    assert name in str(err.value) and "\n" not in str(err.value)
