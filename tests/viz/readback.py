"""Reading a recording back through a local Rerun server, and composing its local transforms into world poses.

``rerun.dataframe`` is gone in 0.41; the server needs datafusion from ``rerun-sdk[catalog]``, in the test extra.
World poses are composed with scipy's rotations, not the recording's own quaternion code."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from tmc_mujoco.result import RunResult


def read(dataset, entity: str, component: str):
    """(times [s], values) of the rows where ``entity`` has ``component`` (latest-at filled rows are dropped)."""
    df = dataset.filter_contents([entity]).reader(index="sim_time").to_pandas()
    col = f"{entity}:{component}"
    assert col in df.columns, f"{col} not in {list(df.columns)}"
    df = df[df[col].notna()]
    t = df["sim_time"].to_numpy().astype("timedelta64[ns]").astype(np.int64) * 1e-9
    return t, list(df[col])


def schema_paths(dataset) -> set[str]:
    return {str(col.entity_path) for col in dataset.schema() if getattr(col, "entity_path", None) is not None}


def read_transforms(dataset, entity: str):
    """(times [s] or None if static, translations (K, 3), quaternions x-y-z-w (K, 4)) of a Transform3D entity."""
    t, trans = read(dataset, entity, "Transform3D:translation")
    if t.size:
        _, quats = read(dataset, entity, "Transform3D:quaternion")
        times = t
    else:  # a fixed body: one static transform
        df = dataset.filter_contents([entity]).reader(index=None).to_pandas()
        trans = [v for v in df[f"{entity}:Transform3D:translation"] if v is not None]
        quats = [v for v in df[f"{entity}:Transform3D:quaternion"] if v is not None]
        assert len(trans) == len(quats) == 1
        times = None
    return times, np.array([v[0] for v in trans], dtype=float), np.array([v[0] for v in quats], dtype=float)


def compose_world_poses(dataset, result: RunResult, entities, t_query):
    """World poses ((M, nbody, 3), Rotation per body) at ``t_query`` from the logged LOCAL transforms (latest-at).

    The root entity ``/world/gantry`` must carry no transform; each body's pose is its parent's pose times its own.
    """
    pos = np.zeros((len(t_query), len(entities), 3))
    rot = [Rotation.identity(len(t_query))] * len(entities)
    for b, entity in enumerate(entities):
        p = result.body_parents[b]
        if entity == "/world/gantry":
            assert p == -1
            for root in ("/world", "/world/gantry"):
                for index in ("sim_time", None):
                    df = dataset.filter_contents([root]).reader(index=index).to_pandas()
                    assert not [c for c in df.columns if "Transform3D" in c], df.columns
            continue
        times, trans, quats = read_transforms(dataset, entity)
        k = np.zeros(len(t_query), dtype=int) if times is None else np.searchsorted(times, t_query + 1e-9) - 1
        assert np.all(k >= 0)
        local_r = Rotation.from_quat(quats[k])  # scipy: x-y-z-w, like Rerun
        if p == -1:
            pos[:, b], rot[b] = trans[k], local_r
        else:
            pos[:, b] = pos[:, p] + rot[p].apply(trans[k])
            rot[b] = rot[p] * local_r
    return pos, rot


def assert_poses_match(result, t_query, pos, rot, *, atol=2e-6):
    ticks = np.round(np.asarray(t_query) / result.control_period).astype(int)
    np.testing.assert_allclose(result.time[ticks], t_query, atol=1e-9)
    for b in range(len(result.body_names)):
        np.testing.assert_allclose(
            pos[:, b], result.body_pos[ticks, b], rtol=0, atol=atol, err_msg=result.body_names[b]
        )
        want = Rotation.from_quat(np.asarray(result.body_quat)[ticks, b][:, [1, 2, 3, 0]])
        assert np.all((rot[b].inv() * want).magnitude() <= 1e-6), result.body_names[b]


def view_names(result) -> list[str]:
    """The names of every view in the default blueprint of ``result``'s recording, nested containers walked."""
    from tmc_mujoco.viz import blueprint

    def views(container):
        for item in container.contents:
            if hasattr(item, "origin"):
                yield item
            else:
                yield from views(item)

    return [view.name for view in views(blueprint.default_blueprint(result, False).root_container)]
