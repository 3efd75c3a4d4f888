; base: the robot, the places it can stand at, and moving between them.
; Every compiled household domain starts from this template.
(define (domain momagraph-base)
  (:requirements :strips :typing)
  (:types agent place item - object
          portable fixed - item
          part appliance container fixture - fixed)
  (:constants robot - agent)
  (:predicates
    (at ?a - agent ?p - place)
    (located ?x - item ?p - place))
  ; navigate (skill: navigate): drive to another place
  (:action navigate
    :parameters (?from ?to - place)
    :precondition (at robot ?from)
    :effect (and (not (at robot ?from)) (at robot ?to))))
