"""Worlds: the YAML format and its errors, ASCII and PNG maps, inflation, laser reveal."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.conftest import png_declaring
from wigwag.config import shipped_configs
from wigwag.errors import ConfigError
from wigwag.robots.grid import FREE, OCCUPIED, UNKNOWN
from wigwag.robots.world import (
    MAX_CELL,
    MAX_RADIUS_CELLS,
    MAX_SENSOR_CELLS,
    MAX_WORLD_CELLS,
    World,
    load_world,
)

ROOMS = """\
##########
#A...#...#
#....#.B.#
#........#
##########
"""


def write(tmp_path: Path, text: str, name: str = "world.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# --- The file format and its errors ----------------------------------------------------


def test_an_unknown_key_is_reported_with_its_line_and_a_did_you_mean_hint(tmp_path: Path) -> None:
    path = write(tmp_path, "resolution: 0.5\nrows: ['###', '#.#', '###']\nrobot_radiu: 0.2\n")
    with pytest.raises(
        ConfigError, match=r"world\.yaml:3: robot_radiu: unknown key .*did you mean 'robot_radius'"
    ):
        World.load(path)


def test_a_bad_value_is_reported_with_its_line_and_field(tmp_path: Path) -> None:
    path = write(tmp_path, "resolution: 0.5\nrows: ['###', '#.#', '###']\nwaypoints:\n  A: [1.0]\n")
    with pytest.raises(ConfigError, match=r"world\.yaml:4: waypoints\.A: .*at least 2"):
        World.load(path)


def test_a_world_needs_either_rows_or_an_image(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="either as 'rows'"):
        World.load(write(tmp_path, "resolution: 0.5\n"))
    with pytest.raises(ConfigError, match="either as 'rows'"):
        World.load(write(tmp_path, "resolution: 0.5\nrows: ['#']\nimage: map.png\n"))


def test_a_waypoint_inside_a_wall_is_reported_with_its_line(tmp_path: Path) -> None:
    text = f"resolution: 0.5\nrows: |\n{_indent(ROOMS)}waypoints:\n  dock: [0.25, 0.25]\n"
    with pytest.raises(
        ConfigError,
        match=r"world\.yaml:9: waypoints\.dock: waypoint dock at \(0\.25, 0\.25\) is inside a wall",
    ):
        World.load(write(tmp_path, text))


def test_a_waypoint_too_close_to_a_wall_for_the_robot_is_reported(tmp_path: Path) -> None:
    text = f"resolution: 0.5\nrows: |\n{_indent(ROOMS)}waypoints:\n  dock: [0.55, 1.0]\n"
    with pytest.raises(
        ConfigError, match=r":9: waypoints\.dock: .*too close to a wall for a robot of radius 0\.2 m"
    ):
        World.load(write(tmp_path, text))


def test_a_parcel_inside_a_wall_is_reported_with_its_line(tmp_path: Path) -> None:
    text = f"resolution: 0.5\nrows: |\n{_indent(ROOMS)}parcels:\n  D: A\n  E: [2.75, 1.5]\n"
    with pytest.raises(
        ConfigError, match=r"world\.yaml:10: parcels\.E: parcel E at \(2\.75, 1\.5\) is inside a wall"
    ):
        World.load(write(tmp_path, text))


def test_a_parcel_at_an_unknown_waypoint_lists_the_waypoints(tmp_path: Path) -> None:
    text = f"resolution: 0.5\nrows: |\n{_indent(ROOMS)}parcels:\n  D: Z\n"
    with pytest.raises(ConfigError, match=r":9: parcels\.D: no waypoint 'Z'; waypoints: A, B"):
        World.load(write(tmp_path, text))


def test_a_start_inside_a_wall_is_reported_with_its_line(tmp_path: Path) -> None:
    text = f"resolution: 0.5\nstart: [2.75, 1.5, 0.0]\nrows: |\n{_indent(ROOMS)}"
    with pytest.raises(
        ConfigError, match=r"world\.yaml:2: start: the start \(2\.75, 1\.5\) is inside a wall"
    ):
        World.load(write(tmp_path, text))


def test_an_unknown_map_character_is_reported_with_its_line_and_column(tmp_path: Path) -> None:
    text = "resolution: 0.5\nrows: |\n  #####\n  #.x.#\n  #####\n"
    with pytest.raises(ConfigError, match=r"world\.yaml:4: rows\[1\]: unknown character 'x' in column 3"):
        World.load(write(tmp_path, text))


def test_a_letter_marked_twice_is_refused(tmp_path: Path) -> None:
    text = "resolution: 0.5\nrows:\n  - '#####'\n  - '#A.A#'\n  - '#####'\n"
    with pytest.raises(ConfigError, match=r"world\.yaml:4: rows\[1\]: waypoint A is marked twice"):
        World.load(write(tmp_path, text))


def test_an_unknown_shipped_world_name_suggests_a_close_one() -> None:
    with pytest.raises(ConfigError, match="did you mean 'warehouse'"):
        load_world("warehose")


# --- ASCII and image maps --------------------------------------------------------------


def test_ascii_rows_parse_north_row_first_into_walls_free_cells_and_waypoints() -> None:
    world = World.from_rows(["#####", "#A..#", "#.?.#", "#####"], 0.5)
    assert world.grid.resolution == pytest.approx(0.5 / 5)  # refined to MAX_CELL or finer
    assert world.grid.resolution <= MAX_CELL
    assert world.grid.shape == (4 * 5, 5 * 5)
    assert world.extent == (0.0, 2.5, 0.0, 2.0)
    # The first row drawn is the north edge, y from 1.5 to 2.0 m.
    assert world.grid.value_at(1.25, 1.75) == OCCUPIED
    assert world.grid.value_at(0.75, 1.25) == FREE  # "A"
    assert world.grid.value_at(1.25, 0.75) == UNKNOWN  # "?"
    assert world.grid.value_at(1.75, 0.75) == FREE
    assert world.waypoints["A"].x == pytest.approx(0.75)
    assert world.waypoints["A"].y == pytest.approx(1.25)
    assert world.waypoints["A"].yaw is None


def test_ragged_rows_are_padded_with_unmapped_cells() -> None:
    world = World.from_rows("####\n#..#\n####", 1.0)
    padded = World.from_rows("######\n#..#\n######", 1.0)
    assert world.grid.shape == (30, 40)
    assert padded.grid.value_at(4.5, 1.5) == UNKNOWN
    assert padded.is_solid(4.5, 1.5)


def test_explicit_waypoints_carry_a_yaw_and_letters_cannot_be_redefined() -> None:
    world = World.from_rows(ROOMS, 0.5, waypoints={"dock": [1.0, 1.0, 1.57]})
    assert world.waypoints["dock"].yaw == pytest.approx(1.57)
    with pytest.raises(ConfigError, match="waypoint A is also marked in rows"):
        World.from_rows(ROOMS, 0.5, waypoints={"A": [1.0, 1.0]})


def test_a_png_map_is_read_as_ros_map_server_reads_one(tmp_path: Path) -> None:
    # 4 x 3 pixels, row 0 at the top: black is a wall, white free, 205 grey unknown.
    pixels = np.array([[0, 0, 0, 0], [0, 254, 205, 0], [0, 254, 254, 0]], dtype=np.uint8)
    assert cv2.imwrite(str(tmp_path / "map.png"), np.repeat(pixels, 20, 0).repeat(20, 1))
    text = (
        "image: map.png\nresolution: 0.05\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\nrobot_radius: 0.1\n"
    )
    world = World.load(write(tmp_path, text, "map.yaml"))  # a ROS map YAML loads unchanged
    assert world.grid.shape == (60, 80)
    assert world.grid.resolution == 0.05
    assert world.extent == (-1.0, 3.0, -2.0, 1.0)
    assert world.grid.value_at(-0.5, 0.5) == OCCUPIED  # top-left pixel
    assert world.grid.value_at(0.5, -0.5) == FREE  # middle row, second column
    assert world.grid.value_at(1.5, -0.5) == UNKNOWN
    assert world.grid.value_at(1.5, -1.5) == FREE  # bottom row: grid row 0 is the image's last


def test_a_negated_png_map_swaps_walls_and_free_space(tmp_path: Path) -> None:
    pixels = np.full((40, 40), 255, dtype=np.uint8)
    pixels[10:30, 10:30] = 0
    assert cv2.imwrite(str(tmp_path / "map.png"), pixels)
    world = World.load(write(tmp_path, "image: map.png\nresolution: 0.1\nnegate: true\nstart: [2.0, 2.0]\n"))
    assert world.grid.value_at(2.0, 2.0) == FREE
    assert world.grid.value_at(0.5, 0.5) == OCCUPIED


def test_a_missing_png_is_reported_with_the_image_line(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"world\.yaml:2: image: could not read .*nowhere\.png"):
        World.load(write(tmp_path, "resolution: 0.05\nimage: nowhere.png\n"))


@pytest.mark.parametrize("image", ["ABSOLUTE", "../outside/map.png", "link.png"])
def test_a_world_image_outside_the_world_folder_is_refused_unread(tmp_path: Path, image: str) -> None:
    # A shared world, as an automaton's macros, may name only files in its own folder or
    # below it (issue 29, item 2): before, an absolute path or a symlink out was read.
    outside = tmp_path / "outside" / "map.png"
    outside.parent.mkdir()
    assert cv2.imwrite(str(outside), np.full((40, 40), 255, dtype=np.uint8))
    folder = tmp_path / "world"
    folder.mkdir()
    (folder / "link.png").symlink_to(outside)
    named = str(outside) if image == "ABSOLUTE" else image
    path = write(folder, f"resolution: 0.1\nimage: {named}\n")
    with pytest.raises(
        ConfigError, match=r"world\.yaml:2: image: .* is outside the world's folder"
    ) as raised:
        World.load(path)
    assert "may only name a map image in its folder or below it" in str(raised.value)


def test_a_world_image_in_a_folder_below_the_world_is_read(tmp_path: Path) -> None:
    (tmp_path / "maps").mkdir()
    assert cv2.imwrite(str(tmp_path / "maps" / "map.png"), np.full((40, 40), 255, dtype=np.uint8))
    world = World.load(write(tmp_path, "resolution: 0.1\nimage: maps/map.png\nstart: [2.0, 2.0]\n"))
    assert world.grid.value_at(2.0, 2.0) == FREE


# --- Shipped worlds --------------------------------------------------------------------


def test_the_shipped_worlds_are_a_warehouse_and_exploration_worlds_that_all_load() -> None:
    names = set(shipped_configs("worlds"))
    assert "warehouse" in names
    assert any(name.startswith("explore_") for name in names)
    for name in names:
        world = load_world(name)
        rows, cols = world.grid.shape
        assert rows * cols <= 200 * 200, name  # small enough for fast planning
        assert world.can_stand(*world.start[:2]), name


def test_the_warehouse_has_positions_a_to_f_and_parcel_d_waiting_at_b() -> None:
    world = load_world("warehouse")
    assert set("ABCDEF") <= set(world.waypoints)
    assert world.parcel_at("D") == "B"  # seed 001: go to B, pick up D, go to C, drop down
    assert world.fully_known
    assert math.dist(world.start[:2], (world.waypoints["B"].x, world.waypoints["B"].y)) > 5


def test_the_exploration_worlds_start_unknown() -> None:
    for name in (n for n in shipped_configs("worlds") if n.startswith("explore_")):
        world = load_world(name)
        assert not world.fully_known
        assert world.known_fraction() == 0.0
        width, height = world.grid.size_m
        assert 10 <= max(width, height) <= 20, name


# --- Geometry --------------------------------------------------------------------------


def test_no_point_of_a_cell_the_robot_may_stand_in_is_closer_than_its_radius_to_a_wall() -> None:
    world = load_world("warehouse")
    rng = np.random.default_rng(0)
    x0, x1, y0, y1 = world.extent
    points = rng.uniform((x0, y0), (x1, y1), size=(4000, 2))
    standing = [p for p in points if world.can_stand(*p)]
    assert len(standing) > 1000
    assert min(world.clearance(*p) for p in standing) >= world.robot_radius
    assert not any(world.collides(*p) for p in standing)


def test_clearance_is_the_distance_to_the_nearest_wall() -> None:
    world = World.from_rows(ROOMS, 0.5)
    assert world.clearance(0.8, 1.25) == pytest.approx(0.3)  # from the west wall's face
    assert world.clearance(2.25, 1.0) == pytest.approx(0.25)  # from the partition's lower corner
    assert world.collides(2.4, 1.2)
    assert not world.collides(1.0, 1.0)


def test_parcel_at_names_the_waypoint_within_reach_and_none_elsewhere() -> None:
    world = World.from_rows(ROOMS, 0.5, parcels={"D": "A", "E": [1.5, 0.75]})
    assert world.parcel_at("D") == "A"
    assert world.parcel_at("E") is None
    with pytest.raises(KeyError, match="parcels: D, E"):
        world.parcel_at("Q")


# --- What the robot knows --------------------------------------------------------------


def test_a_known_world_is_fully_known_from_the_start() -> None:
    world = World.from_rows(ROOMS, 0.5)
    assert world.known_fraction() == 1.0
    assert world.reveal(1.0, 1.0) == 0
    assert world.known.value_at(0.25, 0.25) == OCCUPIED


def test_the_laser_reveals_free_cells_and_wall_faces_but_not_what_lies_behind_a_wall() -> None:
    world = World.from_rows(
        ["##########", "#....#...#", "#....#...#", "#....#...#", "##########"],
        0.5,
        known=False,
        sensor_range=3.0,
    )
    assert world.known_fraction() == 0.0
    gained = world.reveal(1.0, 1.25)
    assert gained > 0
    assert world.known_version == 1
    assert world.known.value_at(1.0, 1.25) == FREE
    assert world.known.value_at(2.0, 0.75) == FREE
    assert world.known.value_at(2.55, 1.25) == OCCUPIED  # the partition's face
    assert world.known.value_at(3.5, 1.25) == UNKNOWN  # behind it
    assert world.reveal(1.0, 1.25) == 0  # nothing new from the same place
    assert world.known_version == 1


def test_the_laser_sees_no_farther_than_its_range() -> None:
    world = World.from_rows(["#" * 32, "#" + "." * 30 + "#", "#" * 32], 0.5, known=False, sensor_range=2.0)
    world.reveal(1.0, 0.75)
    assert world.known.value_at(2.9, 0.75) == FREE
    assert world.known.value_at(3.2, 0.75) == UNKNOWN


def _indent(text: str) -> str:
    return "".join(f"  {line}\n" for line in text.splitlines())


def test_the_example_in_the_module_documentation_loads(tmp_path: Path) -> None:
    import textwrap

    from wigwag.robots import world as module

    assert module.__doc__ is not None
    example = module.__doc__.split("::\n\n", 1)[1].split("\n\nCharacters", 1)[0]
    world = World.load(write(tmp_path, textwrap.dedent(example)))
    assert set(world.waypoints) == {"A", "B", "D", "dock"}
    assert world.parcel_at("box") == "A"
    assert world.start == (1.25, 0.75, 0.0)


# --- Limits ------------------------------------------------------------------------------


def test_a_map_too_large_once_refined_is_refused_before_it_is_allocated(tmp_path: Path) -> None:
    # Each 100 m character would become 1000 x 1000 cells of 0.1 m.
    path = write(tmp_path, "resolution: 100\nrows: ['###', '#.#', '###']\n")
    with pytest.raises(
        ConfigError, match=rf"world\.yaml:2: rows: a map of 3 x 3 \(3000 x 3000 .*limit is {MAX_WORLD_CELLS}"
    ):
        World.load(path)


def test_cells_too_fine_for_the_robot_or_its_laser_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=rf"world\.yaml:1: resolution: .*at most {MAX_RADIUS_CELLS}"):
        World.load(write(tmp_path, "resolution: 1.0e-9\nrows: ['###', '#.#', '###']\n"))
    path = write(
        tmp_path, "resolution: 0.01\nrobot_radius: 0.05\nknown: false\nrows: ['####', '#..#', '####']\n"
    )
    with pytest.raises(ConfigError, match=rf"world\.yaml:\d+: sensor_range: .*at most {MAX_SENSOR_CELLS}"):
        World.load(path)


def test_a_coordinate_beyond_the_limit_is_refused(tmp_path: Path) -> None:
    path = write(
        tmp_path, f"resolution: 0.5\nrows: {ROOMS.splitlines()!r}\nwaypoints: {{far: [1.0e308, 1]}}\n"
    )
    with pytest.raises(ConfigError, match=r"world\.yaml:3: waypoints\.far\[0\]: .*less than or equal to"):
        World.load(path)


@pytest.mark.parametrize(
    ("side", "declared"), [(3000, "3000 x 3000 = 9000000 pixels"), (60000, "3600000000 pixels")]
)
def test_a_world_image_too_large_is_refused_from_its_header_without_decoding_it(
    side: int, declared: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "map.png").write_bytes(png_declaring(side, side))
    decoded: list[str] = []
    monkeypatch.setattr(cv2, "imread", lambda name, *flags: decoded.append(name))
    with pytest.raises(
        ConfigError, match=rf"world\.yaml:2: image: .*{declared}.* limit of {MAX_WORLD_CELLS}"
    ):
        World.load(write(tmp_path, "resolution: 0.1\nimage: map.png\n"))
    assert decoded == []


def test_a_world_png_whose_chunk_runs_past_its_end_is_refused_before_decoding(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _, png = cv2.imencode(".png", np.full((12, 20), 254, np.uint8))
    data = bytearray(png.tobytes())
    data[33] ^= 0x80  # the IDAT chunk's length: OpenCV would allocate 2 GB for it
    (tmp_path / "map.png").write_bytes(bytes(data))
    decoded: list[str] = []
    monkeypatch.setattr(cv2, "imread", lambda name, *flags: decoded.append(name))
    with pytest.raises(ConfigError, match=r"world\.yaml:2: image: .*damaged PNG: its 'IDAT' chunk declares"):
        World.load(write(tmp_path, "resolution: 0.1\nimage: map.png\n"))
    assert decoded == []
