import numpy as np

from traversability import terrain
from traversability.krock import GaitSpec, RobotSpec
from traversability.plots import write_figures
from traversability.plots.threshold import threshold_figures
from traversability.report import figures_section
from traversability.simulation import Physics
from traversability.threshold import calibrate_threshold, obstacle_pose, uphill_pose


def test_poses_face_the_obstacle_and_uphill():
    heights = terrain.wall((300, 300), 0.02, 0, height=0.3, distance=0.5, thickness=0.2, length=0.4)
    x, y, yaw = obstacle_pose(heights, 0.02, distance=0.6)
    # the wall is east of the centre: the robot stands in front of it and faces it
    target = np.array([0.6, 0.0])
    heading = np.array([np.cos(yaw), np.sin(yaw)])
    assert np.dot(target - np.array([x, y]), heading) > 0.3
    ramp = terrain.ramp((300, 300), 0.02, 0, height=0.6, angle=np.pi / 2)  # rises northwards
    _, _, uphill, degrees = uphill_pose(ramp, 0.02, run_length=1.0)
    assert abs(np.sin(uphill) - 1) < 1e-3 and 5 < degrees < 15


def test_a_wall_stops_the_robot_a_gentle_ramp_does_not(tmp_path):
    wall = terrain.wall((300, 300), 0.02, 0, height=0.3, distance=0.5, thickness=0.3, length=1.5)
    ramp = terrain.ramp((400, 400), 0.02, 0, height=0.6, angle=0.0)
    result = calibrate_threshold(
        (wall, 0.02), (ramp, 0.02), RobotSpec(), GaitSpec(), Physics(), 2.0, obstacle_time=8.0, slope_time=6.0
    )
    assert result["obstacle"]["bound"] < 0.2 < result["slope"]["bound"]
    assert (
        result["separated"] and result["obstacle"]["bound"] < result["suggested_threshold"] < result["slope"]["bound"]
    )
    figures = threshold_figures(result, 0.2, "wall", "ramp")
    assert len(figures) == 2
    for fig in figures.values():
        assert fig.axes[0].get_xlabel() == "time (s)"
    # written by plots as one JSON of titled PNGs, read back by the report section by section
    write_figures(figures, tmp_path / "figures.json")
    html = "\n".join(figures_section(tmp_path / "figures.json", "Choosing the label threshold", "intro"))
    assert html.count("<img") == 2 and "Advancement over time on wall" in html
