"""``python -m train.compare`` scores with eval's statistics: the table's Wilson interval and
the paired difference against the expert, on synthetic records."""

from __future__ import annotations

from train.compare import difference_note, table


def _records(wins, n: int = 10) -> list[dict]:
    return [
        {
            "suite": "failure",
            "index": i,
            "scenario": f"failure-r{1 + i % 2}-{i}",
            "seed": 50 + i,
            "success": i in wins,
            "speed_ratio": float(1 + i % 2),
        }
        for i in range(n)
    ]


def test_the_note_gives_the_paired_difference_with_its_t_interval():
    named = {"expert": _records((0, 1, 2, 3, 4, 8)), "residual": _records(range(8))}
    # differences 1, 1, 1 (episodes 5-7), -1 (8), six 0: mean 0.2, se 0.2, t(0.975, 9) 2.262
    assert difference_note(named) == (
        "- residual - expert: +20.0% (paired 95% CI [-25.2%, +65.2%]; "
        "3 episodes won, 1 lost, 10 pairs)"
    )


def test_the_table_gives_wilson_intervals_and_each_speed_ratio():
    named = {"expert": _records((0, 1, 2, 3, 4, 8))}
    text = table(named, {"expert": "agents.expert"})
    # Wilson 6/10: [31.3%, 83.2%]; ratio 1 (even episodes): 0, 2, 4, 8; ratio 2: 1, 3
    assert "| expert | agents.expert | 10 | 60.0% | [31.3%, 83.2%] | 4/5 | 2/5 |" in text
