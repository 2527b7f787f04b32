"""Snakemake entry point of rule card: the robot's picture, climbing sweep and figures for the report."""

from traversability.card import robot_card
from traversability.io import read_json, write_json
from traversability.robots import robot_from_view
from traversability.simulation import physics_spec
from traversability.workflow import run_script


def main(snakemake):
    p = snakemake.params
    card = robot_card(
        robot_from_view(p.robot),
        physics_spec(p.physics),
        read_json(snakemake.input.calibration),
        p.threshold,
        urdf_path=snakemake.input.urdf,
    )
    write_json(card, snakemake.output.card)


run_script(main, snakemake)
