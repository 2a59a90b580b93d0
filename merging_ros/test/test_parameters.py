import rclpy
from rclpy.parameter import Parameter

from merging_ros.parameters import NodeParameter, declare_parameters

TABLE = (NodeParameter("rate", 100.0, "Hz of the loop"), NodeParameter("name", "a", "what it is"))


def test_the_table_is_declared_with_its_descriptions_and_overrides_apply():
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node(
            "parameters_test", context=context, parameter_overrides=[Parameter("rate", value=250.0)]
        )
        values = declare_parameters(node, TABLE)
        assert (values.rate, values.name) == (250.0, "a")
        assert node.describe_parameter("rate").description == "Hz of the loop"
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
        context.destroy()
