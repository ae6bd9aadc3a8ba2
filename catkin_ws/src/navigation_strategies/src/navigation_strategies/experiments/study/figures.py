"""The study's figures (matplotlib, imported inside the functions); each returns the PNG's file name."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from navigation_strategies.analysis.statistics import mean_ci
from navigation_strategies.core.contract import GUIDANCE, PINNED_STATES, STRATEGY_COLOURS, STRATEGY_NAMES, WALL_FOLLOWER
from navigation_strategies.experiments.study.plan import BLOCK, Group, block_means, bumps, change, durations
from navigation_strategies.experiments.study.reference import TUTORIAL

DPI = 80
BUMP_TICKS = (0, 0.5, 1, 2, 5, 10, 20, 50, 100)


def _figure(width, height, rows=1, cols=1, **kw):
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: PLC0415
    from matplotlib.figure import Figure  # noqa: PLC0415

    figure = Figure(figsize=(width, height), layout='constrained')
    FigureCanvasAgg(figure)
    return figure, figure.subplots(rows, cols, squeeze=False, **kw)


def save(figure, path: Path) -> str:
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=DPI)
    return path.name


def plot_learning_curves(groups: Sequence[Group], path: Path, styles=None) -> str:
    figure, axes = _figure(9, 4, 1, 2)
    blocks = 0
    for g in groups:
        for ax, values in ((axes[0, 0], durations), (axes[0, 1], bumps)):
            per_seed = np.array([block_means(r, values) for r in g.runs])
            blocks = max(blocks, per_seed.shape[1])
            stats = [mean_ci(per_seed[:, b]) for b in range(per_seed.shape[1])]
            x = np.arange(1, per_seed.shape[1] + 1) * BLOCK - BLOCK / 2 + 0.5
            mean = [s[0] for s in stats]
            ax.errorbar(x, mean, yerr=[[m - s[1] for m, s in zip(mean, stats)], [s[2] - m for m, s in zip(mean, stats)]],
                        marker='o', capsize=4, label=f'{g.label} ({g.n} seeds)', **(styles or {}).get(g.label, {}))
    for ax, ylabel in ((axes[0, 0], 'mean trial duration (s)'), (axes[0, 1], 'mean bumps per trial')):
        ax.set_xlabel(f'trials (blocks of {BLOCK})')
        ax.set_ylabel(ylabel)
        ax.set_xticks([BLOCK / 2 + 0.5 + BLOCK * b for b in range(blocks)],
                      [f'{BLOCK * b + 1}-{BLOCK * b + BLOCK}' for b in range(blocks)])
        ax.set_ylim(bottom=0)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    figure.suptitle('Learning curves: block means over seeds, 95 % t confidence intervals')
    return save(figure, path)


def plot_first_last(groups: Sequence[Group], path: Path) -> str:
    figure, axes = _figure(6, 4)
    ax = axes[0, 0]
    data = [100 * g.first_last_change() for g in groups]
    ax.boxplot(data, tick_labels=[g.label for g in groups])
    rng = np.random.default_rng(0)
    for i, d in enumerate(data, start=1):
        ax.plot(i + rng.uniform(-0.08, 0.08, len(d)), d, 'o', color='tab:blue', alpha=0.5, markersize=4)
    ax.axhline(0, color='gray', lw=1)
    for run, colour in zip(TUTORIAL['qlearning_runs'], ('tab:red', 'tab:orange')):
        value = 100 * change(run['first'][0], run['last'][0])
        ax.axhline(value, color=colour, ls='--', lw=1, label=f'tutorial run ({value:+.0f} %)')
    ax.set_ylabel(f'median duration, last {BLOCK} vs first {BLOCK} (%)')
    ax.legend(fontsize=8)
    ax.grid(True, axis='y', alpha=0.3)
    figure.suptitle(f'The tutorial\'s first-{BLOCK} / last-{BLOCK} comparison, one point per seed')
    return save(figure, path)


def plot_q_values(group: Group, path: Path) -> str:
    figure, axes = _figure(6, 3.5)
    ax = axes[0, 0]
    width = 0.38
    for action, name in enumerate(STRATEGY_NAMES):
        colour = STRATEGY_COLOURS[action]
        values = np.array([[(r.q_values or {}).get(s, (0.0, 0.0))[action] for s in PINNED_STATES] for r in group.runs])
        x = np.arange(len(PINNED_STATES)) + (action - 0.5) * width
        ax.bar(x, values.mean(axis=0), width, yerr=values.std(axis=0, ddof=1), capsize=4, color=colour, label=name)
    ax.set_xticks(np.arange(len(PINNED_STATES)), PINNED_STATES)
    ax.axhline(0, color='gray', lw=1)
    ax.set_ylabel('Q after the last trial (mean ± SD over seeds)')
    ax.legend(fontsize=8)
    ax.grid(True, axis='y', alpha=0.3)
    return save(figure, path)


def plot_boxes(groups: Sequence[Group], path: Path, title: str) -> str:
    from navigation_strategies.analysis import plots  # noqa: PLC0415

    figure = plots.plot_comparison([(g.label, [t for r in g.runs for t in r.trials]) for g in groups], title)
    return save(figure, path)


def plot_variants(rows: Sequence[tuple[str, tuple, tuple | None]], path: Path) -> str:
    figure, axes = _figure(8, 0.9 + 0.45 * len(rows))
    ax = axes[0, 0]
    y = np.arange(len(rows))[::-1]
    for offset, index, colour, name in ((0.15, 1, 'tab:blue', 'qlearning'), (-0.15, 2, 'tab:gray', 'randomPersist')):
        for yy, row in zip(y, rows):
            est = row[index]
            if est is None:
                continue
            ax.errorbar(est[0], yy + offset, xerr=[[est[0] - est[1]], [est[2] - est[0]]], fmt='o', color=colour,
                        capsize=3, label=name)
    ax.set_yticks(y, [r[0] for r in rows])
    ax.set_xlabel('mean trial duration (s), 95 % CI over seeds')
    ax.grid(True, axis='x', alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    ax.legend(unique.values(), unique.keys(), fontsize=8)
    return save(figure, path)


def plot_contact_map(panels: Sequence[tuple[str, object, Group]], path: Path) -> str:
    """One field picture per (title, World, group): each immobile contact episode a dot, coloured by strategy."""
    from navigation_strategies.analysis import plots  # noqa: PLC0415

    figure, axes = _figure(4.2 * len(panels), 4.6, 1, len(panels))
    for ax, (title, world, group) in zip(axes[0], panels):
        plots.draw_field(ax, plots.field_from_world(world))
        episodes = [e for r in group.runs for e in (r.contact_episodes or ())]
        for strategy in (WALL_FOLLOWER, GUIDANCE):
            points = np.array([(e.x, e.y) for e in episodes if e.strategy == strategy]).reshape(-1, 2)
            ax.plot(points[:, 0], points[:, 1], 'o', markersize=3, alpha=0.5, color=STRATEGY_COLOURS[strategy],
                    label=f'{STRATEGY_NAMES[strategy]} ({len(points)})')
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7, loc='upper left')
    figure.suptitle('Immobile contact episodes (robot centre; the strategy whose commands the walls stopped)')
    return save(figure, path)


def plot_bump_blocks(groups: Sequence[Group], path: Path, original_last10: tuple[float, float, float]) -> str:
    """Per seed: mean bumps of the first vs the last block, one panel per group; the original's range beside."""
    figure, axes = _figure(3.2 * len(groups), 3.6, 1, len(groups), sharey=True)
    low, high, outlier = original_last10
    for ax, g in zip(axes[0], groups):
        first = g.per_seed(lambda r: bumps(r)[:BLOCK].mean())
        last = g.per_seed(lambda r: bumps(r)[-BLOCK:].mean())
        for f, la in zip(first, last):
            ax.plot([0, 1], [f, la], '-o', color='tab:red' if la < f else 'tab:gray', alpha=0.6, markersize=3)
        ax.axhspan(low, high, color='tab:green', alpha=0.25, label='original: 5 runs\' last-10 means')
        ax.axhline(outlier, color='tab:green', ls='--', lw=1, label='original: the 6th run')
        ax.set_xticks([0, 1], [f'first {BLOCK}', f'last {BLOCK}'])
        ax.set_title(g.label, fontsize=9)
        ax.set_yscale('symlog', linthresh=1)
        ax.set_yticks(BUMP_TICKS, [f'{t:g}' for t in BUMP_TICKS])
        ax.grid(True, axis='y', alpha=0.3)
    axes[0, 0].set_ylabel('mean bumps per trial (red: fell)')
    axes[0, 0].legend(fontsize=7)
    return save(figure, path)
