"""The shipped Foxglove layout: one view of a live run and of a recorded bag alike.

Built with the SDK's typed layout classes (``foxglove.layouts``: each panel's config in
the app's own keys) and written to ``config/foxglove_layout.json`` in the form the app
exports and imports (*Layouts* -> *Import from file*): ``configById`` (panel id
``<type>!<name>`` -> config) and ``layout`` (a binary split tree of those ids,
``direction`` and ``splitPercentage``). ``python -m ipmc_motor_ros.live.layout`` writes it;
a test checks the shipped file is this build. Its message paths are those of sim_node's
topics, which the live view serves with the same names and fields (:mod:`.channels`); the
3D panel shows ``/scene`` (live) and ``/visualization`` (sim_node's MarkerArray, in bags)
in the frame ``motor``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import foxglove.layouts as fl

from .channels import SCENE_TOPIC

#: The markers' frame in a bag (sim_node's frame_id default) and the live scene's.
FRAME = 'motor'
#: The 3D camera: 12 cm from the motor (whose strips reach about 4 cm out: a test checks
#: the scene fills the view), tilted 20 deg, with near and far planes at the motor's
#: scale (the app's default near plane, 0.5 m, would clip the whole scene away).
CAMERA = dict(distance=0.12, phi=20.0, fovy=45.0, near=0.001, far=10.0)
#: The four actuators' series colours (one per actuator in every plot).
COLORS = ('#1f77b4', '#ff7f0e', '#2ca02c', '#d62728')
N_ACTUATORS = 4


def _series(path: str, label: str) -> list[fl.PlotSeries]:
    return [fl.PlotSeries(value=f'{path}[{k}]', label=f'{label} {k + 1}', color=COLORS[k],
                          timestamp_method='receiveTime', enabled=True)
            for k in range(N_ACTUATORS)]


def _plot(title: str, series: list[fl.PlotSeries], unit: str) -> fl.PlotPanel:
    return fl.PlotPanel(title=title, config=fl.PlotConfig(
        paths=series, show_legend=True, legend_display='left', sidebar_dimension=120.0,
        y_axis_label=unit))


def message_paths(layout: fl.Layout) -> list[str]:
    """Return every message path the layout's plots read (for the checks)."""
    out = []

    def walk(node):
        if isinstance(node, fl.PlotPanel):
            out.extend(s.value for s in node.config.paths or [])
        for item in getattr(node, 'items', []) or []:
            walk(item.content)
    walk(layout.content)
    return out


def scene_topics(layout: fl.Layout) -> list[str]:
    """Return the topics the layout's 3D panel shows."""
    found = []

    def walk(node):
        if isinstance(node, fl.ThreeDeePanel):
            found.extend(node.config.topics or {})
        for item in getattr(node, 'items', []) or []:
            walk(item.content)
    walk(layout.content)
    return found


def build_layout() -> fl.Layout:
    """Return the motor's layout: the 3D view and parameters left, the plots right."""
    three_d = fl.ThreeDeePanel(title='motor', config=fl.ThreeDeeConfig(
        follow_tf=FRAME, fixed_frame=FRAME,
        camera_state=fl.ThreeDeeCameraState(perspective=True, target=(0.0, 0.0, 0.0),
                                            **CAMERA),
        # (the frame's axes, drawn at metre scale by default, would hide the motor)
        transforms={f'frame:{FRAME}': fl.BaseRendererLayerSettingsTransform(visible=False)},
        topics={'/visualization': fl.BaseRendererRosMarkerTopicSettings(visible=True),
                SCENE_TOPIC: fl.BaseRendererSceneUpdateTopicSettings(visible=True)}))
    angle = _plot('rotor angle', [fl.PlotSeries(
        value='/joint_states.position[0]', label='rotor angle', color='#000000',
        timestamp_method='receiveTime', enabled=True)], 'rad')
    plots = fl.SplitContainer(direction='column', items=[
        fl.SplitItem(content=angle),
        fl.SplitItem(content=_plot('currents', _series('/actuator_currents.data', 'i'),
                                   'A')),
        fl.SplitItem(content=_plot('curvatures', _series('/actuator_curvatures.data',
                                                         'kappa'), '1/m')),
        fl.SplitItem(content=_plot('contact forces', _series('/actuator_states.effort',
                                                             'F'), 'N')),
    ])
    left = fl.SplitContainer(direction='column', items=[
        fl.SplitItem(proportion=3, content=three_d),
        fl.SplitItem(proportion=1, content=fl.ParametersPanel(title='drive')),
    ])
    return fl.Layout(content=fl.SplitContainer(direction='row', items=[
        fl.SplitItem(proportion=1, content=left), fl.SplitItem(proportion=1, content=plots)]))


#: The app's panel type of an SDK ``panelType`` where the two differ.
APP_PANEL_TYPES = {'ThreeDee': '3D'}


def app_layout(layout: fl.Layout) -> dict:
    """Return ``layout`` in the app's import format (configById and a binary split tree)."""
    import json
    config_by_id: dict[str, dict] = {}

    def leaf(panel: fl.BasePanel) -> str:
        d = json.loads(panel.to_json())
        kind = APP_PANEL_TYPES.get(d['panelType'], d['panelType'])
        base = f"{kind}!{(d.get('title') or kind).replace(' ', '_')}"
        pid, k = base, 1
        while pid in config_by_id:
            k += 1
            pid = f'{base}{k}'
        config = dict(d.get('config') or {})
        if d.get('title'):
            config['foxglovePanelTitle'] = d['title']
        config_by_id[pid] = config
        return pid

    def tree(node):
        if isinstance(node, fl.SplitContainer):
            items = list(node.items)

            def pair(rest):
                if len(rest) == 1:
                    return tree(rest[0].content)
                total = sum(i.proportion for i in rest)
                return {'first': tree(rest[0].content), 'second': pair(rest[1:]),
                        'direction': node.direction,
                        'splitPercentage': round(100.0 * rest[0].proportion / total, 3)}
            return pair(items)
        return leaf(node)

    return {'configById': config_by_id, 'globalVariables': layout.variables or {},
            'userNodes': {}, 'playbackConfig': {'speed': 1.0},
            'layout': tree(layout.content)}


def layout_json() -> str:
    """Return the layout as the JSON the shipped file holds (indented, one newline)."""
    import json
    return json.dumps(app_layout(build_layout()), indent=2) + '\n'


def main(argv: list[str] | None = None) -> int:
    """Write the layout to the path given (default: print it)."""
    args = sys.argv[1:] if argv is None else argv
    if args:
        Path(args[0]).write_text(layout_json())
    else:
        sys.stdout.write(layout_json())
    return 0


if __name__ == '__main__':
    sys.exit(main())
