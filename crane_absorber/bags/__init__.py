"""rosbag2 MCAP bags: schema, writer, reader, salvage, recorder, analysis."""
