"""The radio between the robots: the instant, lossless sharing the paper assumes (section IV).

In the paper's cooperative mode "the robots exchange the information (data points)": every
robot's points of a sample reach every other in the same sample, none lost, and the group
pools them into one estimate. Here, with a channel other than ``ideal``, each robot keeps its
own store of its points and of what it *received*; a partner's points of sample k are in a
message that

* arrives ``delay`` samples later (k + delay), or never: lost with probability ``loss``,
  independently (``bernoulli``), or by a two-state Gilbert-Elliott channel per link (sender,
  receiver): from the good state the link turns bad with probability ``to_bad`` a sample,
  back with ``to_good``; a message is lost with probability ``loss`` in the good state and
  ``loss_bad`` in the bad one (bursts of mean length ``1 / to_good`` samples);
* carries at most ``capacity`` points, the nearest first (the sender's shortest ranges: the
  points that matter most to avoidance and lie on the leader's near side);
* is pooled as it was seen: a point sensed ``delay`` samples ago enters the receiver's store
  where it was then, and rides on the leader's known motion only from then on (choice: no
  compensation, so the delay's cost is what it is; the leader moves 1 mm a sample at
  0.1 m/s).

Choice: the robots still start from the mean of their initial guesses (one message at
t = 0, as in the ideal mode), so that a lossless channel without delay gives every robot the
ideal group's estimate to the last bit (a test). Every message's fate is drawn at planning
time from the scenario's seed on its own stream (``default_rng([seed, LINK_STREAM])``).

The log holds, per robot and sample, the points it ``sent`` (put in its message), ``received``
(partners' points that reached it), ``lost`` (partners' points sent to it that never will)
and ``age``: samples since the newest partner point it holds was sensed (-1 before any).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .jit import kernel

#: The channels, in the order of their codes; ``ideal`` is the paper's.
CHANNELS = ("ideal", "bernoulli", "gilbert_elliott")
#: Second word of the seed of the messages' fates: ``default_rng([seed, LINK_STREAM])``.
LINK_STREAM = 3
#: Columns of a robot's row of :attr:`Inbox.heard`.
SENT, RECEIVED, LOST, AGE, NEWEST = range(5)


class Messenger(NamedTuple):
    """The channel, as the loop takes it (built once by :func:`messenger_of`)."""

    active: bool  # a channel other than ideal, in cooperative mode: one store per robot
    delay: int  # [samples] a message arrives this much after it is sent
    capacity: int  # most points a message carries
    delivered: np.ndarray  # (T, N, N) bool: the message robot s sends robot r at k arrives


class Inbox(NamedTuple):
    """The messages under way and what each robot heard; allocated once a run.

    Slot ``k % (delay + 1)`` holds the messages sent at sample k: ``x, y, truth`` (slots, N
    receivers, N senders, m) and ``n`` (slots, N, N) their points."""

    x: np.ndarray
    y: np.ndarray
    truth: np.ndarray  # what each point really hit (ground truth, to score the segmentation)
    n: np.ndarray
    heard: np.ndarray  # (N, 5) int64: sent, received, lost, age, the sample of the newest partner point


def gilbert_elliott(rng, samples: int, links: tuple, params) -> np.ndarray:
    """Whether each message gets through a Gilbert-Elliott channel per link: ``(samples,
    *links)`` bool, each link's state started from its stationary law; ``params`` a
    :class:`~formation_lib.parameters.CommunicationParams` (``loss``, ``loss_bad``,
    ``to_bad``, ``to_good``)."""
    loss, loss_bad, to_bad, to_good = params.loss, params.loss_bad, params.to_bad, params.to_good
    bad = np.empty((samples, *links), dtype=bool)
    settle = to_bad / (to_bad + to_good) if to_bad + to_good > 0 else 0.0
    state = rng.random(links) < settle
    flips = rng.random((samples, *links))
    for k in range(samples):
        bad[k] = state
        state = np.where(state, flips[k] >= to_good, flips[k] < to_bad)
    return rng.random((samples, *links)) >= np.where(bad, loss_bad, loss)


def messenger_of(params, samples: int, robots: int, beams: int, pooled: bool, seed: int) -> Messenger:
    """The :class:`Messenger` of ``params`` (a :class:`~formation_lib.parameters.CommunicationParams`)
    for a run of ``samples`` samples of ``robots`` robots with ``beams`` beams each."""
    capacity = beams if params.capacity is None else min(int(params.capacity), beams)
    if params.channel == "ideal" or not pooled:
        return Messenger(False, 0, capacity, np.ones((0, robots, robots), dtype=bool))
    rng = np.random.default_rng([seed, LINK_STREAM])
    links = (robots, robots)
    if params.channel == "bernoulli":
        delivered = rng.random((samples, *links)) >= params.loss
    else:
        delivered = gilbert_elliott(rng, samples, links, params)
    delivered[:, np.arange(robots), np.arange(robots)] = True  # a robot has its own points
    return Messenger(True, int(params.delay), capacity, delivered)


def new_inbox(messenger: Messenger, robots: int, beams: int) -> Inbox:
    """No message under way yet; nothing heard."""
    slots = messenger.delay + 1 if messenger.active else 1
    heard = np.zeros((robots, 5), dtype=np.int64)
    heard[:, AGE] = heard[:, NEWEST] = -1
    return Inbox(
        np.empty((slots, robots, robots, beams)),
        np.empty((slots, robots, robots, beams)),
        np.empty((slots, robots, robots, beams), dtype=np.int64),
        np.zeros((slots, robots, robots), dtype=np.int64),
        heard,
    )


@kernel
def pool_own(i, readings, into, m):
    """Robot ``i``'s hits of the sample (``readings = (ranges, points, labels)``) into the pool
    ``into = (x, y, owner, truth)`` from row ``m``, in beam order; the rows filled after."""
    ranges, points, labels = readings
    x, y, owner, truth = into
    for j in range(ranges.shape[1]):
        if not math.isnan(ranges[i, j]):
            x[m], y[m] = points[i, j, 0], points[i, j, 1]
            owner[m], truth[m] = i, labels[i, j]
            m += 1
    return m


@kernel
def _nearest(ranges, j, capacity):
    """Whether beam ``j``'s reading is among the ``capacity`` nearest of ``ranges`` (ties to the
    lower beam)."""
    if math.isnan(ranges[j]):
        return False
    ahead = 0
    for q in range(ranges.shape[0]):
        if not math.isnan(ranges[q]) and (ranges[q] < ranges[j] or (ranges[q] == ranges[j] and q < j)):
            ahead += 1
    return ahead < capacity


@kernel
def send(k, readings, messenger, inbox):
    """The "send" phase at sample ``k``: each robot's message of its readings ``readings =
    (ranges, points, labels)`` (its ``capacity`` nearest, in beam order) into slot
    ``k % (delay + 1)`` of every partner whose link delivers it; what is lost is counted."""
    ranges, points, labels = readings
    N, M = ranges.shape
    slot = k % (messenger.delay + 1)
    heard = inbox.heard
    for r in range(N):
        heard[r, SENT] = heard[r, RECEIVED] = heard[r, LOST] = 0
    for s in range(N):
        for r in range(N):
            inbox.n[slot, r, s] = 0
        for j in range(M):
            if not _nearest(ranges[s], j, messenger.capacity):
                continue
            heard[s, SENT] += 1
            for r in range(N):
                if r == s:
                    continue
                if not messenger.delivered[k, s, r]:
                    heard[r, LOST] += 1
                    continue
                q = inbox.n[slot, r, s]
                inbox.x[slot, r, s, q], inbox.y[slot, r, s, q] = points[s, j, 0], points[s, j, 1]
                inbox.truth[slot, r, s, q] = labels[s, j]
                inbox.n[slot, r, s] = q + 1


@kernel
def receive(k, st, readings, messenger, inbox, into):
    """The "share" phase of robot ``st`` behind a channel: its own readings of sample ``k`` and
    the partners' messages sent at ``k - delay`` into the pool ``into = (x, y, owner,
    truth)``, robot by robot in order (as the ideal group pools them); how many points."""
    x, y, owner, truth = into
    N = readings[0].shape[0]
    slot, sent = (k - messenger.delay) % (messenger.delay + 1), k - messenger.delay
    heard = inbox.heard
    m = 0
    for i in range(N):
        if i == st:
            m = pool_own(i, readings, into, m)
        elif sent >= 0:
            for q in range(inbox.n[slot, st, i]):
                x[m], y[m] = inbox.x[slot, st, i, q], inbox.y[slot, st, i, q]
                owner[m], truth[m] = i, inbox.truth[slot, st, i, q]
                m += 1
            heard[st, RECEIVED] += inbox.n[slot, st, i]
            if inbox.n[slot, st, i] > 0:
                heard[st, NEWEST] = sent
    heard[st, AGE] = k - heard[st, NEWEST] if heard[st, NEWEST] >= 0 else -1
    return m


@kernel
def tally(k, ranges, pooled, heard):
    """What each robot heard at sample ``k`` over the ideal channel (``ranges`` (N, m) of the
    sample): pooled, it sent its readings and received every partner's at once; else nothing."""
    N, M = ranges.shape
    total = 0
    for i in range(N):
        heard[i, SENT] = 0
        for j in range(M):
            if pooled and not math.isnan(ranges[i, j]):
                heard[i, SENT] += 1
        total += heard[i, SENT]
    for i in range(N):
        heard[i, RECEIVED], heard[i, LOST] = total - heard[i, SENT], 0
        if heard[i, RECEIVED] > 0:
            heard[i, NEWEST] = k
        heard[i, AGE] = k - heard[i, NEWEST] if heard[i, NEWEST] >= 0 else -1
