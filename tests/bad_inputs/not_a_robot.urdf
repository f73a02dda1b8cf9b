<robot name="not_a_robot"><link name="base_link"/></robot>
