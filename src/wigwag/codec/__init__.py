"""wigwag's wire formats: :mod:`wigwag.codec.jsonl` turns wigwag's types into JSON and back.

One module per wire format, each the only place that format is written or read: the
``--log`` lines, the split pipeline's ``std_msgs/String`` messages and a recording's JSON
topics all come from :mod:`wigwag.codec.jsonl`. (ROS messages are in
:mod:`wigwag.ros.codec`, which needs ``cyclonedds``.) Nothing here imports ROS, DDS or the
pipeline.
"""

from __future__ import annotations
